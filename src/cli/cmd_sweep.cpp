// `coxa sweep model.h5 --anterior A0:A1:STEP --lateral L0:L1:STEP --out sweep.h5`: every
// fragment pose of the grid, streamed chunk by chunk into /sweep of sweep.h5, then the
// optimum, the unmoved baseline and the low-pressure zone.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "cli/commands.hpp"
#include "cli/json_writer.hpp"
#include "cli/sweep_writer.hpp"
#include "coxa/backend.hpp"
#include "coxa/error.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/model_file.hpp"
#include "coxa/optimum.hpp"
#include "coxa/pose_coverage.hpp"
#include "coxa/sweep.hpp"

namespace coxa::cli {

namespace {

using Clock = std::chrono::steady_clock;

struct SweepOptions {
  std::string model, out, anterior, lateral, backend = "auto";
  bool fields = false, strict = false;
  std::size_t chunk = 1024;
};

GridRange parse_grid(const std::string& text, const char* option) {
  double a = 0, b = 0, s = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf:%lf:%lf%c", &a, &b, &s, &tail) != 3)
    throw ConfigError(
        fmt::format("{} '{}': expected START:STOP:STEP in degrees, e.g. -10:30:5", option, text));
  return GridRange{a, b, s};
}

// Per-chunk progress: a redrawn bar on a terminal, else a log line about every 10 %.
class Progress {
 public:
  explicit Progress(bool bar) : bar_(bar), start_(Clock::now()) {}
  void operator()(std::size_t done, std::size_t total) {
    const double s = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = s > 0 ? static_cast<double>(done) / s : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
    const double pct = total ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100;
    if (bar_) {
      const int width = 30, filled = static_cast<int>(pct / 100.0 * width);
      std::fprintf(stderr, "\r[%s%s] %5.1f%%  %zu/%zu poses  %.0f poses/s  ETA %.0f s ",
                   std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), pct, done,
                   total, rate, eta);
      if (done == total) std::fprintf(stderr, "\n");
      std::fflush(stderr);
      return;
    }
    if (pct + 1e-9 >= next_pct_ || done == total) {
      spdlog::info("sweep {:.0f}%: {}/{} poses, {:.0f} poses/s, ETA {:.0f} s", pct, done, total,
                   rate, eta);
      while (next_pct_ <= pct + 1e-9) next_pct_ += 10.0;
    }
  }

 private:
  bool bar_;
  Clock::time_point start_;
  double next_pct_ = 10.0;
};

void check_backend(const std::string& name) {
  if (name == "cuda") {
    make_backend("cuda");  // throws BackendUnavailable with the reason when CUDA is absent
    throw BackendUnavailable(
        "--backend cuda: the CUDA sweep engine is not in this version of "
        "coxa (the CUDA backend solves batches only); use --backend cpu");
  }
  if (name == "auto")
    spdlog::info("backend auto: using the CPU (no GPU sweep engine in this version)");
}

JsonObject pose_json(double peak, double mean, double area, const Coverage& c) {
  JsonObject j;
  j.num("peak_pressure_mpa", peak).num("mean_pressure_mpa", mean).num("contact_area_mm2", area);
  j.num("lce_deg", c.lce_deg)
      .num("ace_deg", c.ace_deg)
      .num("head_coverage_pct", c.head_coverage_pct);
  return j;
}

int run_sweep(const SweepOptions& o, const GlobalOptions& g) {
  Config config = resolve_config(g);
  if (!o.anterior.empty()) config.sweep.anterior_deg = parse_grid(o.anterior, "--anterior");
  if (!o.lateral.empty()) config.sweep.lateral_deg = parse_grid(o.lateral, "--lateral");
  const std::vector<double> anterior = grid_values(config.sweep.anterior_deg);
  const std::vector<double> lateral = grid_values(config.sweep.lateral_deg);
  if (o.chunk == 0) throw ConfigError("--chunk must be at least 1 pose");
  check_backend(o.backend);

  const auto t0 = Clock::now();
  JointModel model;
  std::optional<LabelVolume> labels;
  {
    const h5::File in = h5::File::open_read(o.model);
    model = read_model(in);
    if (in.exists("/model/labels")) labels = read_labels(in);
  }
  const Cut cut = cut_from_config(config.osteotomy, model);
  const Fragment fragment = cut_fragment(model, labels ? &*labels : nullptr, cut);
  // Coverage per pose needs the bones: the label volume of a CT model. A model from meshes has
  // none, and its sweep records NaN coverage (the lce_deg_max constraint is then not applied).
  std::optional<PoseCoverage> pose_coverage;
  if (labels) {
    try {
      pose_coverage.emplace(model, *labels, fragment, config.joint_surface);
    } catch (const InputError& e) {
      spdlog::warn("no coverage per pose: {}", e.what());
    }
  } else {
    spdlog::info("the model has no label volume: coverage per pose is not measured");
  }
  labels.reset();  // Why: the label volume is the largest thing in memory and is done with.
  spdlog::info("fragment: {} of {} joint-surface triangles move{}",
               std::count(fragment.triangle_moves.begin(), fragment.triangle_moves.end(), 1),
               model.surface.size(),
               fragment.voxels ? fmt::format(", {} bone voxels", fragment.voxels) : std::string());

  SweepRequest req;
  req.model = &model;
  req.fragment = fragment;
  req.params = mechanics_params(config, model);
  req.joint_surface = config.joint_surface;
  req.anterior_deg = anterior;
  req.lateral_deg = lateral;
  req.fields = o.fields;
  req.chunk_poses = o.chunk;
  req.threads = g.threads;
  if (pose_coverage)
    req.coverage = [&pose_coverage](const Pose& pose) { return pose_coverage->at(pose); };
  spdlog::info("sweep: {} x {} = {} poses (anterior {}..{} deg, lateral {}..{} deg), chunks of {}",
               anterior.size(), lateral.size(), anterior.size() * lateral.size(), anterior.front(),
               anterior.back(), lateral.front(), lateral.back(), o.chunk);

  const ContactResult baseline =
      solve_pose_direct(model, fragment, req.params, config.joint_surface, Pose{});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // The baseline's coverage comes from the sweep's own measure, so it matches pose (0, 0).
  const Coverage baseline_cov = req.coverage ? req.coverage(Pose{}) : Coverage{nan, nan, nan, nan};

  h5::AtomicPath target(o.out);
  SweepOptimum opt;
  std::size_t failed = 0, poses = 0;
  {
    h5::File file = h5::File::create(target.temp());
    SweepWriter writer(file, anterior, lateral, model.surface.size(), o.fields);
    Progress progress(isatty(2) && !g.quiet && !g.json);
    const std::string device = run_sweep_cpu(
        req, [&](const SweepChunk& c) { writer.write_chunk(c); },
        [&](std::size_t done, std::size_t total) { progress(done, total); });
    opt = find_optimum(writer.optimum_search(config.sweep.lce_deg_max));
    writer.write_result(opt, baseline, baseline_cov, config.sweep.zone_margin_pct);
    write_provenance(file, FileProvenance{to_toml(config), "cpu", device, "sweep"});
    write_model(file, model);
    failed = writer.failed_poses();
    poses = writer.poses();
    file.close();
  }
  target.commit();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  const bool base_ok = baseline.status == SolveStatus::ok;
  const double base_peak = base_ok ? baseline.peak_pressure_mpa : nan;
  const double reduction =
      opt.found && base_ok ? 100.0 * (base_peak - opt.peak_pressure_mpa) / base_peak : nan;
  JsonObject optimum;
  if (opt.found)
    optimum.num("anterior_deg", opt.anterior_deg)
        .num("lateral_deg", opt.lateral_deg)
        .num("peak_pressure_mpa", opt.peak_pressure_mpa)
        .num("lce_deg", opt.lce_deg);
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
  j.object("baseline", base)
      .integer("poses", static_cast<long long>(poses))
      .integer("failed_poses", static_cast<long long>(failed))
      .num("seconds", seconds)
      .str("backend", "cpu")
      .num("reduction_pct", reduction)
      .num("zone_margin_pct", config.sweep.zone_margin_pct)
      .str("out", o.out);
  print_json(g, j.text());

  spdlog::info("wrote {} ({} poses, {} failed, {:.2f} s)", o.out, poses, failed, seconds);
  if (failed) spdlog::warn("{} of {} poses gave no answer (see /sweep/status)", failed, poses);
  if (!opt.found) {
    if (failed == poses)
      spdlog::error("no pose of the sweep has an answer");
    else
      spdlog::error("no pose meets sweep.lce_deg_max = {} deg",
                    config.sweep.lce_deg_max.value_or(nan));
    return static_cast<int>(ExitCode::no_answer);
  }
  spdlog::info(
      "optimum: anterior {} deg, lateral {} deg, peak {:.3f} MPa ({:.1f}% below the "
      "unmoved {:.3f} MPa)",
      opt.anterior_deg, opt.lateral_deg, opt.peak_pressure_mpa, reduction, base_peak);
  if (o.strict && failed) return static_cast<int>(ExitCode::no_answer);
  return 0;
}

}  // namespace

void register_sweep(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Every osteotomy pose of an anterior x lateral grid\n"
      "  coxa sweep model.h5 --anterior -10:30:5 --lateral -10:30:5 --out sweep.h5");
  cmd->add_option("model", o->model, "Joint model file written by `coxa prepare`")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--anterior", o->anterior,
                  "Anterior rotations START:STOP:STEP deg (default: config sweep.anterior_deg)");
  cmd->add_option("--lateral", o->lateral,
                  "Lateral rotations START:STOP:STEP deg (default: config sweep.lateral_deg)");
  cmd->add_option("--out", o->out, "Output sweep file (.h5)")->required();
  cmd->add_option("--backend", o->backend, "Compute backend: auto, cpu or cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  cmd->add_flag("--fields", o->fields, "Also store every pose's pressure map (na, nl, m)");
  cmd->add_flag("--strict", o->strict, "Exit 4 if any pose fails");
  cmd->add_option("--chunk", o->chunk, "Poses solved and written per chunk (memory bound)")
      ->check(CLI::PositiveNumber);
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_sweep(*o, global); }; });
}

}  // namespace coxa::cli
