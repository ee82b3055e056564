// `coxa analyze model.h5 --out result.h5`: contact pressure of the unmoved joint.
#include <spdlog/spdlog.h>

#include "pipeline/analysis.hpp"
#include "coxa/error.hpp"
#include "cli/commands.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"

namespace coxa::cli {

namespace {
struct AnalyzeOptions {
  std::string model, out;
};

int run_analyze(const AnalyzeOptions& o, const GlobalOptions& g) {
  refuse_output_over_input("analyze", o.out, {{"model", o.model}, {"--config file", g.config_file}});
  const Config config = resolve_config(g);
  const JointModel model = read_model(h5::File::open_read(o.model));
  const pipeline::AnalysisRun run = pipeline::analyze_model(model, config, o.out, "analyze");
  pipeline::log_analysis(run);
  print_json(g, pipeline::analysis_json(run).text());
  spdlog::info("wrote {}", o.out);
  return run.result.status == SolveStatus::ok ? 0 : static_cast<int>(ExitCode::no_answer);
}
}  // namespace

void register_analyze(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<AnalyzeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "analyze", "Contact pressure of one pose (no osteotomy)\n"
                 "  coxa analyze model.h5 --out result.h5 --set springs.model=normal --json");
  cmd->add_option("model", o->model, "Joint model file written by `coxa prepare`")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output result file (.h5)")->required();
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_analyze(*o, global); }; });
}

}  // namespace coxa::cli
