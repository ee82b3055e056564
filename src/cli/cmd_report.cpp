// `coxa report RESULT.h5 --out DIR [--model model.h5]`: the figures (SVG + PNG), ParaView files
// and a self-contained report.html from a sweep.h5 (heat map, before / at the optimum) or an
// analysis result.h5 (one pose). docs/report.md.
#include <spdlog/spdlog.h>

#include <iostream>

#include "cli/commands.hpp"
#include "io/json_writer.hpp"
#include "report/report.hpp"

namespace coxa::cli {

namespace {

struct ReportCmdOptions {
  std::string result, out, model;
};

int run_report(const ReportCmdOptions& o, const GlobalOptions& g) {
  refuse_output_over_input("report", o.out,
                           {{"result", o.result}, {"--model", o.model}, {"--config file", g.config_file}});
  report::ReportOptions options;
  if (!o.model.empty()) options.labels_from = o.model;
  const report::ReportFiles files = report::write_report(o.result, o.out, options);
  for (const auto& n : files.notes) spdlog::info("report: {}", n);
  if (g.json) {
    JsonObject j;
    j.str("report", files.html.string()).str("out", o.out);
    j.integer("figures", static_cast<long long>(files.figures.size()));
    j.integer("paraview_files", static_cast<long long>(files.paraview.size()));
    print_json(g, j.text());
  } else if (!g.quiet) {
    std::cout << files.html.string() << "\n";
  }
  return 0;
}

}  // namespace

void register_report(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<ReportCmdOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Figures (SVG, PNG), ParaView files and a self-contained HTML page from a result\n"
      "  coxa report sweep.h5 --out report --model model.h5\n"
      "  (a sweep.h5 gives the full report; an analysis result.h5 a single-pose one; the\n"
      "  config used is the one stored in the file)");
  cmd->add_option("result", o->result, "sweep.h5 (coxa sweep) or result.h5 (coxa analyze)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output folder (created if missing)")->required();
  cmd->add_option("--model", o->model,
                  "model.h5 whose segmentation gives the bone surfaces when RESULT has none")
      ->check(CLI::ExistingFile);
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_report(*o, global); }; });
}

}  // namespace coxa::cli
