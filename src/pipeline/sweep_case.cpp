// run_sweep_case (pipeline/sweep_case.hpp): the body of `coxa sweep`, shared with demo and cohort.
#include "pipeline/sweep_case.hpp"
#include "pipeline/coverage_json.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "io/json_writer.hpp"
#include "pipeline/load_case_results.hpp"
#include "io/sweep_cases_file.hpp"
#include "io/sweep_file.hpp"
#include "coxa/backend.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/pose_coverage.hpp"
#include "coxa/sweep.hpp"
#include "coxa/sweep_memory.hpp"

namespace coxa::pipeline {

namespace {

// "the coverage limits [optimum] (lce_deg in [18, 38] deg; ...)" for the warning that they are
// dropped.
std::string limits_text(const CoverageLimits& limits) {
  std::string set;
  for (std::size_t k = 0; k < kCoverageLimitCount; ++k)
    if (limits.interval[k])
      set += (set.empty() ? "" : "; ") + limit_text(limits, static_cast<CoverageLimit>(k));
  return "[optimum] (" + (set.empty() ? std::string("none set") : set) + ")";
}

using Clock = std::chrono::steady_clock;

// Per-chunk progress: a redrawn bar on a terminal, else a log line about every 10 %.
class Progress {
 public:
  explicit Progress(ProgressStyle style) : style_(style), start_(Clock::now()) {}
  void operator()(std::size_t done, std::size_t total) {
    if (style_ == ProgressStyle::none) return;
    const double s = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = s > 0 ? static_cast<double>(done) / s : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
    const double pct = total ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100;
    if (style_ == ProgressStyle::bar) {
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
  ProgressStyle style_;
  Clock::time_point start_;
  double next_pct_ = 10.0;
};

}  // namespace

JsonObject optimum_json(const SweepOptimum& opt, const PoseGrid* grid, const Coverage* coverage) {
  JsonObject j;
  if (!opt.found) return j;
  j.num("anterior_deg", opt.anterior_deg).num("lateral_deg", opt.lateral_deg);
  if (grid) {
    for (const GridAxis& a : grid->axes())
      if (a.motion != Motion::anterior_deg && a.motion != Motion::lateral_deg)
        j.num(motion_name(a.motion), motion_value(opt.pose, a.motion));
    if (!grid->is_plane()) j.integer("flat_index", static_cast<long long>(opt.index));
  }
  j.num("peak_pressure_mpa", opt.peak_pressure_mpa).num("lce_deg", opt.lce_deg);
  if (coverage) j.object("coverage", coverage_measures_json(*coverage));
  return j;
}

JsonObject limits_json(const CoverageLimits& limits, const Admissibility& a) {
  JsonObject j;
  for (std::size_t k = 0; k < kCoverageLimitCount; ++k) {
    const auto l = static_cast<CoverageLimit>(k);
    const auto& r = limits[l];
    if (!r) {
      j.null(to_string(l));
      continue;
    }
    JsonObject one;
    one.num("min", r->min).num("max", r->max).str("unit", coverage_unit(l));
    one.boolean("applied", a.applied[k]);
    one.integer("poses_ruled_out", static_cast<long long>(a.ruled_out[k]));
    j.object(to_string(l), one);
  }
  return j;
}

namespace {
// "11 x 11 = 121 poses (anterior_deg -10..40 deg, lateral_deg -10..40 deg)" for the log.
std::string grid_text(const PoseGrid& grid) {
  std::string counts, ranges;
  for (const GridAxis& a : grid.axes()) {
    counts += fmt::format("{}{}", counts.empty() ? "" : " x ", a.values.size());
    ranges += fmt::format("{}{} {}..{} {}", ranges.empty() ? "" : ", ", motion_name(a.motion),
                          a.values.front(), a.values.back(), motion_unit(a.motion));
  }
  return fmt::format("{} = {} poses ({})", counts, grid.pose_count(), ranges);
}
}  // namespace

JsonObject timings_json(const SweepCaseResult& r) {
  const SweepTimings& t = r.sweep;
  JsonObject j;
  j.num("total", r.seconds)
      .num("setup", r.setup_s)
      .num("sweep", r.sweep_s)
      .num("sweep_submit", t.submit_s)
      .num("sweep_collect", t.collect_s)
      .num("sweep_host_coverage", t.host_coverage_s)
      .num("sweep_write", t.consume_s)
      .num("device_solve", t.device_solve_s)
      .num("device_coverage", t.device_coverage_s)
      .num("after", r.after_s);
  return j;
}

SweepCaseResult run_sweep_case(const SweepCaseRequest& rq) {
  const Config& config = rq.config;
  const PoseGrid grid = sweep_grid(config.sweep);
  if (rq.chunk_poses == 0) throw ConfigError("chunk: 0 poses per chunk; expected at least 1");
  std::unique_ptr<Backend> backend = make_backend(rq.backend, rq.threads);

  const auto t0 = Clock::now();
  JointModel model;
  std::optional<LabelVolume> labels;
  {
    const h5::File in = h5::File::open_read(rq.model_path);
    model = read_model(in);
    if (in.exists("/model/labels")) labels = read_labels(in);
  }
  // The memory the run will need, against the machine's, before anything of the sweep is
  // allocated (the grid's own bound was checked with the config).
  const SweepMemoryEstimate memory = estimate_sweep_memory(
      static_cast<double>(grid.pose_count()), model.surface.size(), rq.chunk_poses,
      rq.fields, 2, config.load.cases.size());
  spdlog::info("sweep memory estimate {} ({} kept per pose + {} in flight); {} file, uncompressed",
               format_bytes(memory.memory_bytes()), format_bytes(memory.resident_bytes),
               format_bytes(memory.in_flight_bytes), format_bytes(memory.file_bytes));
  check_sweep_memory(memory, physical_memory_bytes());
  const Cut cut = cut_from_config(config.osteotomy, model);
  const Fragment fragment = cut_fragment(model, labels ? &*labels : nullptr, cut);
  // Coverage per pose needs the bones: the label volume of a CT model, or the pelvis surface of
  // a model from meshes (the same maps by ray casting; pose_coverage.hpp). Without either the
  // sweep records NaN coverage and the coverage limits ([optimum]) are not applied.
  const CoverageLimits limits = applied_limits(config.optimum);
  std::optional<PoseCoverage> pose_coverage;
  try {
    if (labels)
      pose_coverage.emplace(model, *labels, fragment, config.joint_surface);
    else if (model.pelvis_surface_mm.triangle_count() > 0)
      pose_coverage.emplace(model, fragment, config.joint_surface);
    else
      spdlog::warn("the model has neither a label volume nor a pelvis surface: coverage per pose "
                   "is not measured and the coverage limits {} are not applied",
                   limits_text(limits));
  } catch (const InputError& e) {
    spdlog::warn("no coverage per pose ({}): the coverage limits {} are not applied", e.what(),
                 limits_text(limits));
  }
  labels.reset();  // Why: the label volume is the largest thing in memory and is done with.
  spdlog::info("fragment: {} of {} joint-surface triangles move{}{}",
               std::count(fragment.triangle_moves.begin(), fragment.triangle_moves.end(), 1),
               model.surface.size(),
               fragment.voxels ? fmt::format(", {} bone voxels", fragment.voxels) : std::string(),
               fragment.pelvis_triangle_moves.empty()
                   ? std::string()
                   : fmt::format(", {} of {} pelvis-surface triangles",
                                 std::count(fragment.pelvis_triangle_moves.begin(),
                                            fragment.pelvis_triangle_moves.end(), 1),
                                 fragment.pelvis_triangle_moves.size()));

  SweepRequest req;
  req.model = &model;
  req.fragment = fragment;
  req.params = mechanics_params(config, model);
  req.cases = load_case_params(config, model);
  req.objective = config.load.objective;
  if (!req.cases.empty())
    spdlog::info("{} load cases, objective \"{}\"", req.cases.size(), to_string(req.objective));
  req.joint_surface = config.joint_surface;
  req.grid = grid;
  req.fields = rq.fields;
  req.chunk_poses = rq.chunk_poses;
  req.threads = rq.threads;
  if (pose_coverage) {
    req.coverage = [&pose_coverage](const Pose& pose) { return pose_coverage->at(pose); };
    req.device_coverage = &*pose_coverage;  // the CUDA backend measures it on the GPU
  }
  spdlog::info("sweep: {}, chunks of {}", grid_text(grid), rq.chunk_poses);

  SweepCaseResult res;
  res.lce_limit_applied = pose_coverage.has_value() && limits[CoverageLimit::lce_deg].has_value();
  std::vector<ContactResult> case_baselines;
  for (const LoadCaseParams& c : req.cases)
    case_baselines.push_back(solve_pose_direct(model, fragment, c.params, config.joint_surface, Pose{}));
  res.baseline = req.cases.empty()
                     ? solve_pose_direct(model, fragment, req.params, config.joint_surface, Pose{})
                     : combine_case_results(case_baselines, req.cases, req.objective).result;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // The baseline's coverage comes from the sweep's own measure, so it matches pose (0, 0).
  res.baseline_coverage = req.coverage ? req.coverage(Pose{}) : Coverage::unknown();
  res.model_coverage = model.coverage.value_or(Coverage::unknown());

  AtomicPath target(rq.out_path);
  {
    h5::File file = h5::File::create(target.temp());
    SweepWriter writer(file, grid, model.surface.size(), rq.fields);
    std::optional<SweepCasesWriter> cases_writer;
    if (!req.cases.empty()) cases_writer.emplace(file, req.cases, req.objective, grid);
    Progress progress(rq.progress);
    const auto t_sweep = Clock::now();
    res.setup_s = std::chrono::duration<double>(t_sweep - t0).count();
    res.sweep = backend->sweep(
        req,
        [&](const SweepChunk& c) {
          writer.write_chunk(c);
          if (cases_writer) cases_writer->write_chunk(c);
        },
        [&](std::size_t done, std::size_t total) { progress(done, total); });
    res.sweep_s = std::chrono::duration<double>(Clock::now() - t_sweep).count();
    res.admissibility = judge_coverage(writer.coverage(), limits);
    res.limits = limits;
    const OptimumSearch search = writer.optimum_search(
        res.admissibility.any_applied() ? &res.admissibility.admissible : nullptr);
    res.optimum = find_optimum(search);
    res.optimum_coverage =
        res.optimum.found ? writer.coverage()[res.optimum.index] : Coverage::unknown();
    writer.write_limits(res.admissibility, limits);
    res.low_pressure_zone = res.optimum.found
                                ? low_pressure_zone(*search.peak_pressure_mpa, *search.status,
                                                    res.optimum.peak_pressure_mpa, config.sweep.zone_margin_pct)
                                : std::vector<std::uint8_t>(writer.poses(), 0);
    writer.write_result(res.optimum, res.baseline, res.baseline_coverage, res.low_pressure_zone,
                        config.sweep.zone_margin_pct);
    // The local grids of the refinement through the same backend and request (no fields).
    const LocalSweep solve_local = [&](const PoseGrid& local_grid) {
      SweepRequest local = req;
      local.grid = local_grid;
      local.fields = false;
      std::vector<LocalOutcome> out;
      backend->sweep(
          local,
          [&](const SweepChunk& c) {
            for (const PoseOutcome& o : c.outcomes)
              out.push_back({static_cast<std::int32_t>(o.status), o.peak_pressure_mpa,
                             o.coverage.lce_deg,
                             res.admissibility.first_broken(o.coverage, limits) == kNoBrokenLimit});
          },
          {});
      return out;
    };
    res.robust = plan_robust(config, grid, search, res.optimum, solve_local);
    write_robust_plan(file, res.robust, grid);
    if (cases_writer) {
      cases_writer->write_result(res.optimum.found, res.optimum.index, case_baselines);
      res.objective = to_string(req.objective);
      for (std::size_t k = 0; k < req.cases.size(); ++k) {
        LoadCasePeaks p;
        p.name = req.cases[k].name;
        p.preset = req.cases[k].load.preset;
        p.weight = req.cases[k].weight;
        p.magnitude_n = req.cases[k].load.magnitude_n;
        p.optimum_peak_pressure_mpa =
            res.optimum.found ? cases_writer->peak_pressure_mpa(k, res.optimum.index) : nan;
        const bool ok = case_baselines[k].status == SolveStatus::ok;
        p.baseline_peak_pressure_mpa = ok ? case_baselines[k].peak_pressure_mpa : nan;
        p.baseline_status = to_string(case_baselines[k].status);
        res.load_cases.push_back(p);
      }
    }
    res.backend = backend->name();
    res.device = backend->device();
    write_provenance(file, FileProvenance{to_toml(config), res.backend, res.device, rq.command});
    write_model(file, model);
    res.failed_poses = writer.failed_poses();
    res.poses = writer.poses();
    file.close();
  }
  target.commit();
  res.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  res.after_s = res.seconds - res.setup_s - res.sweep_s;
  res.grid = grid;
  if (const GridAxis* a = grid.axis(Motion::anterior_deg)) res.anterior_deg = a->values;
  if (const GridAxis* l = grid.axis(Motion::lateral_deg)) res.lateral_deg = l->values;
  const bool base_ok = res.baseline.status == SolveStatus::ok;
  res.reduction_pct = res.optimum.found && base_ok
                          ? 100.0 * (res.baseline.peak_pressure_mpa - res.optimum.peak_pressure_mpa) /
                                res.baseline.peak_pressure_mpa
                          : nan;
  return res;
}

}  // namespace coxa::pipeline
