// prepare_ct (pipeline/prepare_ct.hpp).
#include "pipeline/prepare_ct.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <string>
#include <vector>

#include "pipeline/prepare_segmentation.hpp"
#include "coxa/anterior_pelvic_plane.hpp"
#include "coxa/ct_io.hpp"
#include "coxa/ct_prepare.hpp"
#include "coxa/find_pelvic_landmarks.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/model_quality.hpp"
#include "pipeline/coverage_json.hpp"
#include "pipeline/spring_lengths_json.hpp"

namespace coxa::pipeline {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<double> xyz(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

// What the hip frame was built on, for the log.
std::string describe_frame(const JointModel& model) {
  if (!model.pelvic_landmarks)
    return fmt::format("hip frame from the patient axes: {}", model.frame_fallback_reason);
  const PelvicLandmarks& l = *model.pelvic_landmarks;
  const AppOrientation o = app_orientation(l);
  auto at = [](const Eigen::Vector3d& p) {
    return fmt::format("({:.1f}, {:.1f}, {:.1f})", p.x(), p.y(), p.z());
  };
  return fmt::format("hip frame from the anterior pelvic plane: ASIS right {} left {}, pubic "
                     "right {} left {} (LPS mm); inter-ASIS {:.0f} mm, tilt {:.1f} deg, rotation "
                     "{:.1f} deg to the scanner's coronal plane",
                     at(l.asis_right_mm), at(l.asis_left_mm), at(l.pubic_right_mm),
                     at(l.pubic_left_mm), inter_asis_distance_mm(l), o.tilt_deg, o.rotation_deg);
}

JsonObject landmarks_json(const PelvicLandmarks& l) {
  const AppOrientation o = app_orientation(l);
  JsonObject j;
  j.array("asis_right_mm", xyz(l.asis_right_mm))
      .array("asis_left_mm", xyz(l.asis_left_mm))
      .array("pubic_right_mm", xyz(l.pubic_right_mm))
      .array("pubic_left_mm", xyz(l.pubic_left_mm))
      .num("inter_asis_mm", inter_asis_distance_mm(l))
      .num("tilt_deg", o.tilt_deg)
      .num("rotation_deg", o.rotation_deg);
  return j;
}
JsonObject quality_json(const ModelQuality& q) {
  JsonObject spaces;
  for (std::size_t i = 0; i < q.joint_space_mm.size(); ++i)
    spaces.num("p" + std::to_string(spring_length_percentiles[i]), q.joint_space_mm[i]);
  JsonObject j;
  j.integer("pelvis_voxels", q.pelvis_voxels)
      .integer("femur_voxels", q.femur_voxels)
      .num("head_radius_mm", q.head_radius_mm)
      .num("head_fit_rms_mm", q.head_fit_rms_mm)
      .object("joint_space_mm", spaces)
      .str("segmentation_method", q.segmentation_method)
      .str("split_method", q.split_method)
      .str("frame_source", q.frame_source)
      .strings("warnings", q.warnings);
  return j;
}
}  // namespace

JsonObject prepare_ct(const CtPrepareRequest& req, const Config& config) {
  const LabelImportOptions label_options = label_import_options(req);
  const auto t0 = std::chrono::steady_clock::now();
  CtReadOptions read_options;
  if (!req.series.empty()) read_options.series_uid = req.series;
  const CtImage ct = read_ct(req.input, read_options);
  const double t_read = seconds_since(t0);
  const auto& dims = ct.hu.geometry.dims;
  spdlog::info("read {} CT: {} x {} x {} voxels at {:.3g} x {:.3g} x {:.3g} mm ({:.2f} s)",
               ct.metadata.format, dims[0], dims[1], dims[2], ct.hu.geometry.spacing_mm.x(),
               ct.hu.geometry.spacing_mm.y(), ct.hu.geometry.spacing_mm.z(), t_read);

  const PreparedLabels segmentation = segment_or_import(ct, req, label_options, config);
  const LabelVolume& labels = segmentation.labels;

  const auto t_app = std::chrono::steady_clock::now();
  PelvicLandmarkOptions app_options;
  app_options.bone_threshold_hu = config.segmentation.bone_threshold_hu;
  app_options.threads = req.threads;
  const PelvicLandmarkSearch pelvis = find_pelvic_landmarks(ct.hu, app_options);
  spdlog::info("anterior pelvic plane's landmarks {} ({:.2f} s)",
               pelvis.landmarks ? "found" : "not found", seconds_since(t_app));

  CtPrepareReport report;
  const auto t2 = std::chrono::steady_clock::now();
  JointModel model = prepare_from_ct(ct.hu, labels, label_options.side, config.joint_surface,
                                     &report, &pelvis);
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
  spdlog::info("{}", describe_frame(model));
  const ModelQuality quality = assess_model(model, labels, report, segmentation.provenance.method,
                                            segmentation.provenance.split_method);
  for (const auto& w : quality.warnings) spdlog::warn("{}", w);
  const SpringLengthSummary lengths =
      summarize_spring_lengths(model.surface, config.material.min_thickness_mm);
  if (lengths.warning) spdlog::warn("{}", *lengths.warning);

  h5::AtomicPath target(req.out);
  {
    h5::File file = h5::File::create(target.temp());
    write_provenance(file, FileProvenance{to_toml(config), "cpu", "cpu", "prepare"});
    write_model(file, model);
    write_labels(file, labels);
    write_segmentation_provenance(file, segmentation.provenance);
    write_model_quality(file, quality);
    write_spring_lengths(file, lengths);
    file.close();
  }
  target.commit();
  const Eigen::Vector3d c = model.hip_to_patient.block<3, 1>(0, 3);
  JsonObject j;
  j.str("model", req.out)
      .str("input_format", ct.metadata.format)
      .num("lce_deg", cov.lce_deg)
      .object("coverage", coverage_json(model.coverage))
      .array("head_center_patient_mm", {c.x(), c.y(), c.z()})
      .num("head_radius_mm", model.head_radius_mm)
      .num("acetabulum_radius_mm", model.acetabulum_radius_mm)
      .integer("springs", static_cast<long long>(report.springs))
      .num("thickness_median_mm", report.thickness_median_mm)
      .str("side", to_string(model.side))
      .str("frame_source", model.frame_source)
      .object("segmentation", segmentation.json)
      .object("quality", quality_json(quality))
      .object("spring_lengths", spring_lengths_json(lengths));
  if (model.pelvic_landmarks)
    j.object("pelvic_landmarks", landmarks_json(*model.pelvic_landmarks)).null("frame_fallback_reason");
  else
    j.null("pelvic_landmarks").str("frame_fallback_reason", model.frame_fallback_reason);
  j.num("seconds", seconds_since(t0));
  spdlog::info("wrote {} ({:.2f} s in all)", req.out, seconds_since(t0));
  return j;
}

}  // namespace coxa::pipeline
