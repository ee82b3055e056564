// The quality report of a CT-derived model (model_quality.hpp).
#include "coxa/model_quality.hpp"

#include <fmt/format.h>

#include "coxa/spring_lengths.hpp"

namespace coxa {

ModelQuality assess_model(const JointModel& model, const LabelVolume& labels,
                          const CtPrepareReport& report, const std::string& segmentation_method,
                          const std::string& split_method) {
  ModelQuality q;
  for (std::uint8_t v : labels.data) {
    q.pelvis_voxels += v == label_pelvis;
    q.femur_voxels += v == label_femur;
  }
  q.head_radius_mm = model.head_radius_mm;
  q.head_fit_rms_mm = report.head_fit_rms_mm;
  const JointSurface& s = model.surface;
  for (std::size_t i = 0; i < spring_length_percentiles.size(); ++i)
    q.joint_space_mm[i] = weighted_percentile(s.thickness_mm, s.area_mm2, spring_length_percentiles[i]);
  q.segmentation_method = segmentation_method;
  q.split_method = split_method;
  q.frame_source = model.frame_source;
  if (q.head_radius_mm < adult_head_radius_min_mm || q.head_radius_mm > adult_head_radius_max_mm)
    q.warnings.push_back(fmt::format(
        "femoral head radius {:.1f} mm lies outside the adult range {:g}-{:g} mm: check the "
        "segmentation (a child's hip, or a sphere fitted to something else)",
        q.head_radius_mm, adult_head_radius_min_mm, adult_head_radius_max_mm));
  const double median = q.joint_space_mm[2];
  if (median < adult_joint_space_min_mm || median > adult_joint_space_max_mm)
    q.warnings.push_back(fmt::format(
        "median joint space {:.2f} mm lies outside the adult range {:g}-{:g} mm: check the "
        "segmentation (bones fused across the joint, or cartilage loss)",
        median, adult_joint_space_min_mm, adult_joint_space_max_mm));
  const double slice_mm = labels.geometry.spacing_mm.maxCoeff();
  if (slice_mm > thick_slice_mm)
    q.warnings.push_back(fmt::format(
        "the CT's coarsest spacing is {:.1f} mm, over {:g} mm: the joint space and the "
        "acetabular rim are not resolved, and the centre-edge angles can move by 10 degrees "
        "with where the slices fall; a thinner reconstruction is better",
        slice_mm, thick_slice_mm));
  return q;
}

}  // namespace coxa
