#include "cli/prepare_ct.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "cli/json_writer.hpp"
#include "cli/prepare_segmentation.hpp"
#include "coxa/ct_io.hpp"
#include "coxa/ct_prepare.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/model_file.hpp"

namespace coxa::cli {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int run_prepare_ct(const CtPrepareRequest& req, const GlobalOptions& g) {
  const Config config = resolve_config(g);
  const LabelImportOptions label_options = label_import_options(req, g);
  const auto t0 = std::chrono::steady_clock::now();
  CtReadOptions read_options;
  if (!req.series.empty()) read_options.series_uid = req.series;
  const CtImage ct = read_ct(req.input, read_options);
  const double t_read = seconds_since(t0);
  const auto& dims = ct.hu.geometry.dims;
  spdlog::info("read {} CT: {} x {} x {} voxels at {:.3g} x {:.3g} x {:.3g} mm ({:.2f} s)",
               ct.metadata.format, dims[0], dims[1], dims[2], ct.hu.geometry.spacing_mm.x(),
               ct.hu.geometry.spacing_mm.y(), ct.hu.geometry.spacing_mm.z(), t_read);

  const PreparedLabels segmentation = segment_or_import(ct, req, label_options, config, g);
  const LabelVolume& labels = segmentation.labels;

  CtPrepareReport report;
  const auto t2 = std::chrono::steady_clock::now();
  JointModel model = prepare_from_ct(ct.hu, labels, label_options.side, config.joint_surface, &report);
  model.source_description = ct.metadata.format + " CT";  // never names or IDs
  if (!segmentation.source.empty()) model.source_description += ", " + segmentation.source;
  const double t_geom = seconds_since(t2);
  const Coverage& cov = *model.coverage;
  spdlog::info("femoral head radius {:.2f} mm (fit rms {:.2f} mm); {} joint-surface triangles, "
               "thickness median {:.2f} mm; LCE {:.1f} deg, ACE {:.1f} deg, AI {:.1f} deg, "
               "head coverage {:.1f} % ({:.2f} s)",
               model.head_radius_mm, report.head_fit_rms_mm, report.springs,
               report.thickness_median_mm, cov.lce_deg, cov.ace_deg, cov.acetabular_index_deg,
               cov.head_coverage_pct, t_geom);
  spdlog::info("hip frame from the {} (the anterior pelvic plane needs landmarks outside a hip "
               "CT's usual field of view)", model.frame_source == "patient_axes" ? "patient axes" : model.frame_source);

  h5::AtomicPath target(req.out);
  {
    h5::File file = h5::File::create(target.temp());
    write_provenance(file, FileProvenance{to_toml(config), "cpu", "cpu", "prepare"});
    write_model(file, model);
    write_labels(file, labels);
    write_segmentation_provenance(file, segmentation.provenance);
    file.close();
  }
  target.commit();
  const Eigen::Vector3d c = model.hip_to_patient.block<3, 1>(0, 3);
  JsonObject coverage;
  coverage.num("lce_deg", cov.lce_deg)
      .num("ace_deg", cov.ace_deg)
      .num("acetabular_index_deg", cov.acetabular_index_deg)
      .num("head_coverage_pct", cov.head_coverage_pct);
  JsonObject j;
  j.str("model", req.out)
      .str("input_format", ct.metadata.format)
      .num("lce_deg", cov.lce_deg)
      .object("coverage", coverage)
      .array("head_center_patient_mm", {c.x(), c.y(), c.z()})
      .num("head_radius_mm", model.head_radius_mm)
      .num("acetabulum_radius_mm", model.acetabulum_radius_mm)
      .integer("springs", static_cast<long long>(report.springs))
      .num("thickness_median_mm", report.thickness_median_mm)
      .str("side", to_string(model.side))
      .str("frame_source", model.frame_source)
      .object("segmentation", segmentation.json)
      .num("seconds", seconds_since(t0));
  print_json(g, j.text());
  spdlog::info("wrote {} ({:.2f} s in all)", req.out, seconds_since(t0));
  return 0;
}

}  // namespace coxa::cli
