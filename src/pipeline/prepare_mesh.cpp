// prepare_mesh (pipeline/prepare_mesh.hpp).
#include "pipeline/prepare_mesh.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <cmath>
#include <sstream>
#include <vector>

#include "io/atomic_path.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/prepare.hpp"
#include "coxa/spring_lengths.hpp"
#include "pipeline/coverage_json.hpp"
#include "pipeline/spring_lengths_json.hpp"

namespace coxa::pipeline {

namespace {

HeadSphere parse_head_sphere(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw ConfigError(fmt::format("--head-sphere '{}': '{}' is not a number; expected X,Y,Z,R "
                                    "in mm", text, item));
    }
  }
  if (v.size() != 4)
    throw ConfigError(fmt::format("--head-sphere '{}' has {} values; expected 4 (X,Y,Z,R in mm)",
                                  text, v.size()));
  // Why: std::stod reads "nan" and "inf"; name the value that is not finite, not the radius.
  constexpr const char* kNames[] = {"X (centre x)", "Y (centre y)", "Z (centre z)", "R (radius)"};
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw ConfigError(fmt::format("--head-sphere '{}': {} = {} is not a finite number; expected "
                                    "X,Y,Z,R as 4 finite numbers in mm",
                                    text, kNames[i], v[i]));
  return HeadSphere{Eigen::Vector3d(v[0], v[1], v[2]), v[3]};
}

}  // namespace

JsonObject prepare_mesh(const MeshPrepareRequest& o, const Config& config) {
  MeshPrepareInput input;
  input.side = side_from_string(o.side);
  input.frame = mesh_frame_from_string(o.mesh_frame);
  // No default: cartilage layers taken for bone surfaces give the articular gap as the spring
  // length (too stiff, and on the floor where the layers overlap), so the user says which.
  if (o.mesh_kind.empty())
    throw ConfigError("prepare: say what the meshes are with --mesh-kind cartilage (closed "
                      "cartilage layers, as MRI-based segmentations give) or --mesh-kind bone "
                      "(subchondral bone surfaces: pelvis and femur from a CT segmentation)");
  input.kind = mesh_kind_from_string(o.mesh_kind);
  if (o.femoral_head.empty() == o.head_sphere.empty())
    throw ConfigError("prepare: give exactly one of --femoral-head MESH or --head-sphere X,Y,Z,R");
  if (o.acetabulum.empty())
    throw ConfigError("prepare: give a CT (INPUT) or segmented surfaces (--acetabulum MESH with "
                      "--femoral-head MESH or --head-sphere X,Y,Z,R)");
  input.acetabulum = read_mesh(o.acetabulum);
  input.description = "acetabulum " + std::filesystem::path(o.acetabulum).filename().string();
  if (!o.femoral_head.empty()) {
    input.femoral_head = read_mesh(o.femoral_head);
    input.description +=
        ", femoral head " + std::filesystem::path(o.femoral_head).filename().string();
  } else {
    input.head_sphere = parse_head_sphere(o.head_sphere);
    input.description += ", head sphere " + o.head_sphere;
  }
  PrepareReport report;
  const JointModel model = prepare_from_meshes(input, config.joint_surface, &report);
  spdlog::info("{} of {} acetabular triangles are springs ({} hidden from the head, {} oblique, "
               "{} without head below, {} gap out of range, {} without a bone side)",
               report.springs, report.input_triangles, report.hidden_from_head, report.oblique,
               report.no_head_below, report.gap_out_of_range, report.no_bone_side);
  const SpringLengthSummary lengths =
      summarize_spring_lengths(model.surface, config.material.min_thickness_mm);
  spdlog::info("femoral head radius {:.2f} mm (fit rms {:.2f} mm); spring length (bone to bone) "
               "p5/p50/p95 {:.2f}/{:.2f}/{:.2f} mm, {:.1f} % of the area on the {:g} mm floor",
               model.head_radius_mm, report.head_fit_rms_mm, lengths.percentile_mm[0],
               lengths.percentile_mm[2], lengths.percentile_mm[4], lengths.area_on_floor_pct,
               lengths.floor_mm);
  if (input.kind == MeshKind::cartilage)
    spdlog::info("cartilage layers: acetabular {:.2f} mm, femoral {:.2f} mm, articular gap {:.2f} mm "
                 "(medians); the layers overlap over {:.1f} % of the area",
                 report.acetabular_layer_median_mm, report.femoral_layer_median_mm,
                 report.gap_median_mm, report.overlap_area_pct);
  spdlog::info("acetabular opening: radiographic inclination {:.1f} deg, anteversion {:.1f} deg",
               report.inclination_deg, report.anteversion_deg);
  if (model.coverage)
    spdlog::info("coverage (from the acetabulum mesh's rim): LCE {:.1f} deg, ACE {:.1f} deg, AI "
                 "{:.1f} deg, head coverage {:.1f} %",
                 model.coverage->lce_deg, model.coverage->ace_deg,
                 model.coverage->acetabular_index_deg, model.coverage->head_coverage_pct);
  if (lengths.warning) spdlog::warn("{}", *lengths.warning);
  h5::AtomicPath target(o.out);
  {
    h5::File file = h5::File::create(target.temp());
    write_provenance(file, FileProvenance{to_toml(config), "cpu", "cpu", "prepare"});
    write_model(file, model);
    write_spring_lengths(file, lengths);
    file.close();
  }
  target.commit();
  const Eigen::Vector3d c = model.hip_to_patient.block<3, 1>(0, 3);
  JsonObject j;
  j.str("model", o.out)
      .integer("input_triangles", static_cast<long long>(report.input_triangles))
      .integer("springs", static_cast<long long>(report.springs))
      .array("head_center_patient_mm", {c.x(), c.y(), c.z()})
      .num("head_radius_mm", model.head_radius_mm)
      .num("head_fit_rms_mm", report.head_fit_rms_mm)
      .str("mesh_kind", model.mesh_kind)
      .num("thickness_median_mm", report.thickness_median_mm)
      .num("thickness_min_mm", report.thickness_min_mm)
      .num("thickness_max_mm", report.thickness_max_mm)
      .object("spring_lengths", spring_lengths_json(lengths))
      .num("inclination_deg", report.inclination_deg)
      .num("anteversion_deg", report.anteversion_deg)
      .object("coverage", coverage_json(model.coverage))
      .str("side", to_string(model.side))
      .str("frame_source", model.frame_source)
      .str("frame_fallback_reason", model.frame_fallback_reason);
  if (input.kind == MeshKind::cartilage) {
    JsonObject layers;
    layers.num("gap_median_mm", report.gap_median_mm)
        .num("acetabular_layer_median_mm", report.acetabular_layer_median_mm)
        .num("femoral_layer_median_mm", report.femoral_layer_median_mm)
        .num("overlap_area_pct", report.overlap_area_pct);
    j.object("cartilage_layers", layers);
  }
  spdlog::info("wrote {}", o.out);
  return j;
}

}  // namespace coxa::pipeline
