// `coxa prepare CT [--labels SEG [--label BONE=VALUE]...] --out model.h5` and
// `coxa prepare --acetabulum MESH (--femoral-head MESH | --head-sphere X,Y,Z,R) --out model.h5`
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <sstream>

#include "cli/commands.hpp"
#include "pipeline/prepare_ct.hpp"
#include "pipeline/prepare_mesh.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/prepare.hpp"

namespace coxa::cli {

namespace {

struct PrepareOptions {
  std::string input;  // a CT: DICOM folder, .nii/.nii.gz, .mha/.mhd
  std::string series;
  std::string acetabulum, femoral_head, head_sphere, out, side = "right", mesh_frame = "lps";
  std::string mesh_kind;
  std::string labels;                      // an external segmentation of the CT
  std::vector<std::string> label_options;  // --label BONE=VALUE
};

int run_prepare(const PrepareOptions& o, const GlobalOptions& g) {
  refuse_output_over_input("prepare", o.out,
                           {{"CT input", o.input},
                            {"--labels", o.labels},
                            {"--acetabulum", o.acetabulum},
                            {"--femoral-head", o.femoral_head},
                            {"--config file", g.config_file}});
  if (o.input.empty()) {
    if (!o.labels.empty() || !o.label_options.empty())
      throw ConfigError("prepare: --labels and --label give the segmentation of a CT; expected a "
                        "CT (INPUT) with them");
    pipeline::MeshPrepareRequest rq{o.acetabulum, o.femoral_head, o.head_sphere, o.side,
                                    o.mesh_frame, o.out, o.mesh_kind};
    print_json(g, pipeline::prepare_mesh(rq, resolve_config(g)).text());
    return 0;
  }
  if (!o.acetabulum.empty() || !o.femoral_head.empty() || !o.head_sphere.empty())
    throw ConfigError("prepare: give either a CT (INPUT) or surfaces (--acetabulum ...), not both");
  const Config config = resolve_config(g);
  const pipeline::CtPrepareRequest rq{o.input, o.series, o.side, o.out, o.labels, o.label_options, g.threads};
  print_json(g, pipeline::prepare_ct(rq, config).text());
  return 0;
}

}  // namespace

void register_prepare(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<PrepareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "prepare", "Build a joint model (model.h5) from a CT or from segmented surfaces\n"
                 "  coxa prepare ct-folder/ --side right --out model.h5\n"
                 "  coxa prepare ct.nii.gz --labels segmentation.nii.gz --side left --out model.h5\n"
                 "  coxa prepare --acetabulum acetabular_cartilage.stl --femoral-head femoral_cartilage.stl \\\n"
                 "      --mesh-kind cartilage --mesh-frame ras --out model.h5\n"
                 "  coxa prepare --acetabulum pelvis.stl --femoral-head femur.stl --mesh-kind bone --out model.h5");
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
  cmd->add_option("--acetabulum", o->acetabulum,
                  "Acetabular surface (STL, PLY, OBJ), mm: the acetabular cartilage layer, or the "
                  "pelvis (or acetabulum) bone surface")
      ->check(CLI::ExistingFile);
  cmd->add_option("--femoral-head", o->femoral_head,
                  "Femoral surface (STL, PLY, OBJ), mm: the femoral head cartilage layer, or the "
                  "femur (or femoral head) bone surface")
      ->check(CLI::ExistingFile);
  cmd->add_option("--mesh-kind", o->mesh_kind,
                  "What the surfaces are (required with --acetabulum): cartilage (closed "
                  "cartilage layers) | bone (subchondral bone surfaces)")
      ->check(CLI::IsMember({"cartilage", "bone"}));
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
