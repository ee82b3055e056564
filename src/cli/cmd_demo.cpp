// `coxa demo [--out DIR]`: the pipeline on the bundled analytic hip. It writes the socket as
// an STL, reads it back through the same mesh path `coxa prepare` uses, and analyses the
// unmoved joint under the configured load (default: the seed's one-legged stance).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "cli/analysis_summary.hpp"
#include "cli/commands.hpp"
#include "coxa/error.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/model_file.hpp"
#include "coxa/prepare.hpp"

namespace coxa::cli {

namespace {
struct DemoOptions {
  std::string out = "coxa-demo";
};

int run_demo(const DemoOptions& o, const GlobalOptions& g) {
  const Config config = resolve_config(g);
  const std::filesystem::path dir(o.out);
  std::filesystem::create_directories(dir);
  const AnalyticHip hip;
  MeshPrepareInput input = analytic_hip_input(hip);
  const auto stl = dir / "acetabulum.stl";
  {
    h5::AtomicPath target(stl);
    write_stl(input.acetabulum, target.temp());
    target.commit();
  }
  input.acetabulum = read_mesh(stl);
  PrepareReport report;
  const JointModel model = prepare_from_meshes(input, config.joint_surface, &report);
  const auto model_path = dir / "model.h5";
  {
    h5::AtomicPath target(model_path);
    h5::File file = h5::File::create(target.temp());
    write_provenance(file, FileProvenance{to_toml(config), "cpu", "cpu", "demo"});
    write_model(file, model);
    file.close();
    target.commit();
  }
  const auto result_path = dir / "result.h5";
  const AnalysisRun run = analyze_model(model, config, result_path, "demo");
  log_analysis(run);
  if (g.json) {
    JsonObject j = analysis_json(run);
    j.str("model", model_path.string()).str("result", result_path.string());
    print_json(g, j.text());
  } else if (!g.quiet) {
    const ContactResult& r = run.result;
    std::cout << fmt::format(
        "coxa demo: {}\n"
        "  joint surface   {} triangles, thickness {:.2f} mm\n"
        "  load            {} preset, {:.0f} N on the pelvis\n"
        "  status          {}\n"
        "  peak pressure   {:.3f} MPa\n"
        "  mean pressure   {:.3f} MPa\n"
        "  contact area    {:.0f} mm^2\n"
        "  files           {}, {}, {}\n",
        model.source_description, model.surface.size(), report.thickness_median_mm,
        run.load.preset, run.load.magnitude_n, to_string(r.status), r.peak_pressure_mpa,
        r.mean_pressure_mpa, r.contact_area_mm2, stl.string(), model_path.string(),
        result_path.string());
  }
  return run.result.status == SolveStatus::ok ? 0 : static_cast<int>(ExitCode::no_answer);
}
}  // namespace

void register_demo(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Run the pipeline on the bundled analytic hip and print the summary\n"
              "  coxa demo --out coxa-demo");
  cmd->add_option("--out", o->out, "Output folder (default: coxa-demo)");
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_demo(*o, global); }; });
}

}  // namespace coxa::cli
