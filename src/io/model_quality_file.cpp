// /model/quality and /model/spring_lengths: what the prepare step found (model_quality.hpp,
// spring_lengths.hpp), in model.h5.
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/model_quality.hpp"

namespace coxa {

void write_model_quality(h5::File& file, const ModelQuality& q) {
  const std::string g = "/model/quality";
  file.create_group(g);
  file.set_attr(g, "pelvis_voxels", q.pelvis_voxels);
  file.set_attr(g, "femur_voxels", q.femur_voxels);
  file.set_attr(g, "segmentation_method", q.segmentation_method);
  if (!q.split_method.empty()) file.set_attr(g, "split_method", q.split_method);
  file.set_attr(g, "frame_source", q.frame_source);
  file.write_scalar(g + "/head_radius_mm", q.head_radius_mm, "mm");
  file.write_scalar(g + "/head_fit_rms_mm", q.head_fit_rms_mm, "mm");
  file.write(g + "/joint_space_percentiles_mm",
             std::vector<double>(q.joint_space_mm.begin(), q.joint_space_mm.end()),
             {q.joint_space_mm.size()}, "mm");
  file.set_attr(g + "/joint_space_percentiles_mm", "percentiles", std::string("5,25,50,75,95"));
  file.write_strings(g + "/warnings", q.warnings);
}

void write_spring_lengths(h5::File& file, const SpringLengthSummary& s) {
  const std::string g = "/model/spring_lengths";
  file.create_group(g);
  file.write(g + "/percentiles_mm", std::vector<double>(s.percentile_mm.begin(), s.percentile_mm.end()),
             {s.percentile_mm.size()}, "mm");
  file.set_attr(g + "/percentiles_mm", "percentiles", std::string("5,25,50,75,95"));
  file.write_scalar(g + "/floor_mm", s.floor_mm, "mm");
  file.set_attr(g, "springs_on_floor", static_cast<std::int64_t>(s.springs_on_floor));
  file.write_scalar(g + "/area_on_floor_pct", s.area_on_floor_pct, "%");
}

}  // namespace coxa
