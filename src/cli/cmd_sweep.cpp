// `coxa sweep model.h5 --anterior A0:A1:STEP --lateral L0:L1:STEP --out sweep.h5`: every
// fragment pose of the grid, streamed chunk by chunk into /sweep of sweep.h5, then the
// optimum, the unmoved baseline and the low-pressure zone.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "cli/commands.hpp"
#include "io/json_writer.hpp"
#include "pipeline/coverage_json.hpp"
#include "pipeline/sweep_case.hpp"
#include "coxa/coverage_limits.hpp"
#include "coxa/error.hpp"
#include "coxa/optimum.hpp"
#include "coxa/sweep.hpp"

namespace coxa::cli {

namespace {

struct SweepOptions {
  std::string model, out, anterior, lateral, backend = "auto";
  std::string axial, medial, distal, anterior_shift;  // the other motions (empty: not swept)
  std::string robust_deg, robust_mm;  // --robust-deg / --robust-mm: shorthands for [optimum]
  bool fields = false, strict = false;
  std::size_t chunk = 1024;
};

// `--anterior A:B:S` is shorthand for `--set sweep.anterior_deg=[A, B, S]`: it becomes that
// override (after every --set), so the config's rule checks it and its errors name the option.
ConfigOverride grid_override(const std::string& key, const std::string& text, const char* option,
                             const char* unit = "degrees") {
  double a = 0, b = 0, s = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf:%lf:%lf%c", &a, &b, &s, &tail) != 3)
    throw ConfigError(fmt::format("{} '{}': expected START:STOP:STEP in {}, e.g. {}", option, text,
                                  unit, std::string(unit) == "mm" ? "0:10:2" : "-10:30:5"));
  return {fmt::format("{}=[{}, {}, {}]", key, toml_float(a), toml_float(b), toml_float(s)),
          fmt::format("{} {}", option, text)};
}

JsonObject pose_json(double peak, double mean, double area, const Coverage& c) {
  JsonObject j;
  j.num("peak_pressure_mpa", peak).num("mean_pressure_mpa", mean).num("contact_area_mm2", area);
  j.num("lce_deg", c.lce_deg)
      .num("ace_deg", c.ace_deg)
      .num("head_coverage_pct", c.head_coverage_pct);
  j.object("coverage", pipeline::coverage_measures_json(c));
  return j;
}

int run_sweep(const SweepOptions& o, const GlobalOptions& g) {
  refuse_output_over_input("sweep", o.out, {{"model", o.model}, {"--config file", g.config_file}});
  pipeline::SweepCaseRequest rq;
  std::vector<ConfigOverride> shorthands;
  if (!o.anterior.empty())
    shorthands.push_back(grid_override("sweep.anterior_deg", o.anterior, "--anterior"));
  if (!o.lateral.empty())
    shorthands.push_back(grid_override("sweep.lateral_deg", o.lateral, "--lateral"));
  if (!o.axial.empty()) shorthands.push_back(grid_override("sweep.axial_deg", o.axial, "--axial"));
  if (!o.medial.empty())
    shorthands.push_back(grid_override("sweep.medial_mm", o.medial, "--medial", "mm"));
  if (!o.distal.empty())
    shorthands.push_back(grid_override("sweep.distal_mm", o.distal, "--distal", "mm"));
  if (!o.anterior_shift.empty())
    shorthands.push_back(
        grid_override("sweep.anterior_mm", o.anterior_shift, "--anterior-shift", "mm"));
  // Why strings: the config's rule checks the value and its error names the option.
  if (!o.robust_deg.empty())
    shorthands.push_back({"optimum.robust_deg=" + o.robust_deg, "--robust-deg " + o.robust_deg});
  if (!o.robust_mm.empty())
    shorthands.push_back({"optimum.robust_mm=" + o.robust_mm, "--robust-mm " + o.robust_mm});
  rq.config = resolve_config(g, shorthands);
  if (o.chunk == 0) throw ConfigError("--chunk 0: expected at least 1 pose per chunk");
  rq.model_path = o.model;
  rq.out_path = o.out;
  rq.backend = o.backend;
  rq.fields = o.fields;
  rq.chunk_poses = o.chunk;
  rq.threads = g.threads;
  rq.progress = progress_style(g);
  const pipeline::SweepCaseResult res = pipeline::run_sweep_case(rq);
  const Config& config = rq.config;
  const ContactResult& baseline = res.baseline;
  const Coverage& baseline_cov = res.baseline_coverage;
  const SweepOptimum& opt = res.optimum;
  const std::size_t failed = res.failed_poses, poses = res.poses;
  const double seconds = res.seconds;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool base_ok = baseline.status == SolveStatus::ok;
  const double base_peak = base_ok ? baseline.peak_pressure_mpa : nan;
  const double reduction = res.reduction_pct;
  const JsonObject optimum = pipeline::optimum_json(opt, &res.grid, &res.optimum_coverage);
  JsonObject base = pose_json(base_peak, base_ok ? baseline.mean_pressure_mpa : nan,
                              base_ok ? baseline.contact_area_mm2 : nan, baseline_cov);
  base.str("status", to_string(baseline.status));
  JsonObject j;
  j.num("peak_pressure_mpa", base_peak)
      .num("mean_pressure_mpa", base_ok ? baseline.mean_pressure_mpa : nan)
      .num("contact_area_mm2", base_ok ? baseline.contact_area_mm2 : nan)
      .num("lce_deg", baseline_cov.lce_deg);
  if (opt.found)
    j.object("optimum", optimum);
  else
    j.null("optimum");
  if (res.robust.robust.found)
    j.object("robust_optimum", pipeline::robust_optimum_json(res.robust, res.grid));
  else
    j.null("robust_optimum");
  if (res.robust.refine_ran && res.robust.refined.found)
    j.object("refined_optimum", pipeline::refined_optimum_json(res.robust, res.grid));
  else
    j.null("refined_optimum");
  j.object("baseline", base)
      .integer("poses", static_cast<long long>(poses))
      .integer("failed_poses", static_cast<long long>(failed))
      .num("seconds", seconds)
      .object("timings_s", pipeline::timings_json(res))
      .str("backend", res.backend)
      .str("device", res.device)
      .num("reduction_pct", reduction)
      .num("zone_margin_pct", config.sweep.zone_margin_pct)
      .boolean("lce_limit_applied", res.lce_limit_applied)
      .object("limits", pipeline::limits_json(res.limits, res.admissibility))
      .str("out", o.out);
  if (!res.load_cases.empty()) {
    // Each case's own peak at the optimum and unmoved; the totals above are the cases combined.
    // Keyed by case name, in case order.
    JsonObject cases;
    for (const pipeline::LoadCasePeaks& c : res.load_cases) {
      JsonObject k;
      k.str("preset", c.preset)
          .num("weight", c.weight)
          .num("magnitude_n", c.magnitude_n)
          .num("optimum_peak_pressure_mpa", c.optimum_peak_pressure_mpa)
          .num("baseline_peak_pressure_mpa", c.baseline_peak_pressure_mpa)
          .str("baseline_status", c.baseline_status);
      cases.object(c.name, k);
    }
    j.str("objective", res.objective).object("load_cases", cases);
  }
  print_json(g, j.text());

  spdlog::info("wrote {} ({} poses, {} failed, {:.2f} s)", o.out, poses, failed, seconds);
  const SweepTimings& t = res.sweep;
  spdlog::info("time: {:.2f} s before the sweep, {:.2f} s sweeping ({:.2f} s in the solver, {:.2f} s host "
               "coverage, {:.2f} s writing; device {:.2f} s solving, {:.2f} s coverage), {:.2f} s after",
               res.setup_s, res.sweep_s, t.collect_s, t.host_coverage_s, t.consume_s, t.device_solve_s,
               t.device_coverage_s, res.after_s);
  if (failed) spdlog::warn("{} of {} poses gave no answer (see /sweep/status)", failed, poses);
  if (!opt.found) {
    if (failed == poses)
      spdlog::error("no pose of the sweep has an answer");
    else if (const auto most = res.admissibility.most_ruling_out())
      spdlog::error("no pose meets every coverage limit of [optimum]: {} ruled out the most "
                    "poses ({} of {}; /sweep/broken_limit gives each pose's first broken limit)",
                    limit_text(res.limits, *most),
                    res.admissibility.ruled_out[static_cast<std::size_t>(*most)], poses);
    else
      spdlog::error("no pose of the sweep meets the coverage limits of [optimum]");
    return static_cast<int>(ExitCode::no_answer);
  }
  std::string others;  // the optimum's other swept motions
  for (const GridAxis& a : res.grid.axes())
    if (a.motion != Motion::anterior_deg && a.motion != Motion::lateral_deg)
      others += fmt::format(", {} {} {}", motion_name(a.motion), motion_value(opt.pose, a.motion),
                            motion_unit(a.motion));
  if (!res.robust.robust.found)
    spdlog::warn("no robust optimum: the plan's pose cannot be shown robust to {:g} deg of "
                 "surgical error on this grid (see /sweep/robust_optimum)",
                 config.optimum.robust_deg);
  spdlog::info(
      "optimum: anterior {} deg, lateral {} deg{}, peak {:.3f} MPa ({:.1f}% below the "
      "unmoved {:.3f} MPa)",
      opt.anterior_deg, opt.lateral_deg, others, opt.peak_pressure_mpa, reduction, base_peak);
  if (o.strict && failed) return static_cast<int>(ExitCode::no_answer);
  return 0;
}

}  // namespace

void register_sweep(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Every osteotomy pose of a grid over the fragment's motions (anterior x lateral by default)\n"
      "  coxa sweep model.h5 --anterior -10:30:5 --lateral -10:30:5 --out sweep.h5\n"
      "  coxa sweep model.h5 --axial -10:10:5 --medial 0:10:2 --out sweep.h5");
  cmd->add_option("model", o->model, "Joint model file written by `coxa prepare`")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--anterior", o->anterior,
                  "Anterior rotations START:STOP:STEP deg: shorthand for "
                  "--set sweep.anterior_deg=[START, STOP, STEP]");
  cmd->add_option("--lateral", o->lateral,
                  "Lateral rotations START:STOP:STEP deg: shorthand for "
                  "--set sweep.lateral_deg=[START, STOP, STEP]");
  cmd->add_option("--axial", o->axial,
                  "Axial rotations START:STOP:STEP deg (swept when given): shorthand for "
                  "--set sweep.axial_deg=[START, STOP, STEP]");
  cmd->add_option("--medial", o->medial,
                  "Medial translations START:STOP:STEP mm (along -x): shorthand for "
                  "--set sweep.medial_mm=[START, STOP, STEP]");
  cmd->add_option("--distal", o->distal,
                  "Distal translations START:STOP:STEP mm (along -z): shorthand for "
                  "--set sweep.distal_mm=[START, STOP, STEP]");
  cmd->add_option("--anterior-shift", o->anterior_shift,
                  "Anterior translations START:STOP:STEP mm (along +y): shorthand for "
                  "--set sweep.anterior_mm=[START, STOP, STEP]");
  cmd->add_option("--robust-deg", o->robust_deg,
                  "Radius of surgical error on rotations (deg) for the robust optimum: "
                  "shorthand for --set optimum.robust_deg=R (default 4)");
  cmd->add_option("--robust-mm", o->robust_mm,
                  "Radius of surgical error on translations (mm): shorthand for "
                  "--set optimum.robust_mm=R (default 2)");
  cmd->add_option("--out", o->out, "Output sweep file (.h5)")->required();
  cmd->add_option("--backend", o->backend, "Compute backend: auto, cpu or cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  cmd->add_flag("--fields", o->fields, "Also store every pose's pressure map (grid shape, m)");
  cmd->add_flag("--strict", o->strict, "Exit 4 if any pose fails");
  cmd->add_option("--chunk", o->chunk, "Poses solved and written per chunk (memory bound)")
      ->check(CLI::PositiveNumber);
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_sweep(*o, global); }; });
}

}  // namespace coxa::cli
