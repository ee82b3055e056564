// `coxa prepare CT [--labels SEG [--label BONE=VALUE]...] --out model.h5` and
// `coxa prepare --acetabulum MESH (--femoral-head MESH | --head-sphere X,Y,Z,R) --out model.h5`
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <sstream>

#include "cli/commands.hpp"
#include "cli/prepare_ct.hpp"
#include "cli/json_writer.hpp"
#include "coxa/error.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/model_file.hpp"
#include "coxa/prepare.hpp"

namespace coxa::cli {

namespace {

struct PrepareOptions {
  std::string input;  // a CT: DICOM folder, .nii/.nii.gz, .mha/.mhd
  std::string series;
  std::string acetabulum, femoral_head, head_sphere, out, side = "right", mesh_frame = "lps";
  std::string labels;                      // an external segmentation of the CT
  std::vector<std::string> label_options;  // --label BONE=VALUE
};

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
  return HeadSphere{Eigen::Vector3d(v[0], v[1], v[2]), v[3]};
}

int run_prepare_mesh(const PrepareOptions& o, const GlobalOptions& g) {
  const Config config = resolve_config(g);
  MeshPrepareInput input;
  input.side = side_from_string(o.side);
  input.frame = mesh_frame_from_string(o.mesh_frame);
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
               "{} without head below, {} gap out of range)",
               report.springs, report.input_triangles, report.hidden_from_head, report.oblique,
               report.no_head_below, report.gap_out_of_range);
  spdlog::info("femoral head radius {:.2f} mm; thickness min/median/max {:.2f}/{:.2f}/{:.2f} mm",
               model.head_radius_mm, report.thickness_min_mm, report.thickness_median_mm,
               report.thickness_max_mm);
  h5::AtomicPath target(o.out);
  {
    h5::File file = h5::File::create(target.temp());
    write_provenance(file, FileProvenance{to_toml(config), "cpu", "cpu", "prepare"});
    write_model(file, model);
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
      .num("thickness_median_mm", report.thickness_median_mm)
      .num("thickness_min_mm", report.thickness_min_mm)
      .num("thickness_max_mm", report.thickness_max_mm)
      .str("side", to_string(model.side))
      .str("frame_source", model.frame_source)
      .str("frame_fallback_reason", model.frame_fallback_reason);
  print_json(g, j.text());
  spdlog::info("wrote {}", o.out);
  return 0;
}

int run_prepare(const PrepareOptions& o, const GlobalOptions& g) {
  if (o.input.empty()) {
    if (!o.labels.empty() || !o.label_options.empty())
      throw ConfigError("prepare: --labels and --label give the segmentation of a CT; expected a "
                        "CT (INPUT) with them");
    return run_prepare_mesh(o, g);
  }
  if (!o.acetabulum.empty() || !o.femoral_head.empty() || !o.head_sphere.empty())
    throw ConfigError("prepare: give either a CT (INPUT) or surfaces (--acetabulum ...), not both");
  return run_prepare_ct(
      CtPrepareRequest{o.input, o.series, o.side, o.out, o.labels, o.label_options}, g);
}

}  // namespace

void register_prepare(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<PrepareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "prepare", "Build a joint model (model.h5) from a CT or from segmented surfaces\n"
                 "  coxa prepare ct-folder/ --side right --out model.h5\n"
                 "  coxa prepare ct.nii.gz --labels segmentation.nii.gz --side left --out model.h5\n"
                 "  coxa prepare --acetabulum acetabulum.stl --head-sphere 0,0,0,22.5 --out model.h5");
  cmd->add_option("input", o->input,
                  "CT: a DICOM series folder, .nii/.nii.gz or .mha/.mhd (else give surfaces)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--series", o->series, "SeriesInstanceUID to use when a folder holds several");
  cmd->add_option("--labels", o->labels,
                  "External segmentation of the CT (.nii/.nii.gz, .nrrd/.nhdr/.seg.nrrd, "
                  ".mha/.mhd) used instead of coxa's own; TotalSegmentator's labels by default "
                  "(docs/external-labels.md)")
      ->check(CLI::ExistingFile);
  // One value per occurrence, so that `--label femur=76 CT` never takes the CT as a label.
  cmd->add_option("--label", o->label_options,
                  "BONE=VALUE (repeatable): which label of --labels is the femur or the pelvis, "
                  "a label number or a segment name, e.g. --label femur=76 --label pelvis=78")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--acetabulum", o->acetabulum, "Acetabular surface (STL, PLY, OBJ), mm")
      ->check(CLI::ExistingFile);
  cmd->add_option("--femoral-head", o->femoral_head, "Femoral head surface (STL, PLY, OBJ), mm")
      ->check(CLI::ExistingFile);
  cmd->add_option("--head-sphere", o->head_sphere, "Femoral head as a sphere X,Y,Z,R (mm)");
  cmd->add_option("--side", o->side, "Which hip: left | right")->check(CLI::IsMember({"left", "right"}));
  cmd->add_option("--mesh-frame", o->mesh_frame,
                  "Frame of the mesh files: lps (DICOM patient, default) | ras")
      ->check(CLI::IsMember({"lps", "ras", "LPS", "RAS"}));
  cmd->add_option("--out", o->out, "Output model file (.h5)")->required();
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_prepare(*o, global); }; });
}

}  // namespace coxa::cli
