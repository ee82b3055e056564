// The one sweep driver, whatever the backend: enumerates the grid's poses, cuts them into
// chunks (memory stays bounded by the chunk for any grid), keeps the backend's slots busy,
// measures coverage on the host while the device solves, fills the defaults of poses without
// an answer, and hands the chunks to the consumer in pose order with progress after each.
// A backend only turns a chunk of poses into totals (PoseSolver, include/coxa/backend.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <limits>
#include <vector>

#include "coxa/backend.hpp"
#include "coxa/error.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa {

namespace {

// The grid's enumeration has its one home in PoseGrid (coxa/pose_grid.hpp): a flat index is
// row-major over the axes, first slowest, the order of SweepChunk::first_pose and of the
// consumer's datasets.
std::size_t pose_count(const SweepRequest& r) { return r.grid.pose_count(); }

Pose pose_at(const SweepRequest& r, std::size_t flat) { return r.grid.pose_at(flat); }

void check_formulation(const std::string& f) {
  if (f != "batched" && f != "fused" && f != "direct")
    throw ConfigError(fmt::format("sweep formulation '{}'; expected batched, fused or direct", f));
}

// What a pose without an answer reads: NaN totals for a failed solve, NaN coverage where none
// is measured.
void fill_defaults(PoseOutcome& o, const Coverage& coverage) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (o.status != SolveStatus::ok) o.peak_pressure_mpa = o.mean_pressure_mpa = o.contact_area_mm2 = nan;
  o.coverage = coverage;
}

struct InFlight {
  int slot = 0;
  std::size_t first = 0;
  std::vector<Pose> poses;
};

}  // namespace

std::size_t Backend::chunk_poses(const SweepRequest& request) const {
  return std::max<std::size_t>(1, request.chunk_poses);
}

SweepTimings Backend::sweep(const SweepRequest& req, const ChunkConsumer& consume,
                            const ProgressCallback& progress) {
  if (!req.model) throw ConfigError("sweep: no model");
  check_formulation(req.formulation);
  SweepTimings timings;
  const std::size_t total = pose_count(req);
  if (total == 0) {
    pose_solver(req, 1);  // an empty grid still builds the tables, so bad parameters still throw
    for (const SweepRequest& r : case_requests(req)) pose_solver(r, 1);
    return timings;
  }
  using Clock = std::chrono::steady_clock;
  // Adds the seconds since `since` to `to` and restarts the clock.
  auto lap = [](Clock::time_point& since, double& to) {
    const Clock::time_point now = Clock::now();
    to += std::chrono::duration<double>(now - since).count();
    since = now;
  };
  const std::size_t chunk = std::max<std::size_t>(1, chunk_poses(req));
  const std::size_t m = req.model->surface.size();
  const int threads = host_threads();
  // One solver per load case (the tables carry the load), each fed every chunk; without
  // cases the one solver of req.params. Coverage does not depend on the load: measured once.
  std::vector<SweepRequest> per_case = case_requests(req);
  // Coverage does not depend on the load: only the first case's solver may measure it.
  for (std::size_t k = 1; k < per_case.size(); ++k) per_case[k].device_coverage = nullptr;
  if (req.fields && per_case.size() > 1)
    throw ConfigError(fmt::format("--fields with {} load cases: pressure maps are stored for one "
                                  "load only; sweep a single case to keep its maps",
                                  per_case.size()));
  std::vector<std::unique_ptr<PoseSolver>> solvers;
  for (const SweepRequest& r : per_case) solvers.push_back(pose_solver(r, std::min(chunk, total)));
  if (per_case.empty()) solvers.push_back(pose_solver(req, std::min(chunk, total)));
  std::vector<double> weights;
  for (const LoadCaseParams& c : req.cases) weights.push_back(c.weight);
  int min_slots = solvers.front()->slots();
  for (const auto& s : solvers) min_slots = std::min(min_slots, s->slots());
  const auto slots = static_cast<std::size_t>(std::max(1, min_slots));
  // The first solver measures coverage on its device (the request gave it the maps): its
  // outcomes carry it, and the host only copies it.
  const bool device_coverage = req.coverage && req.device_coverage && solvers.front()->measures_coverage();

  std::deque<InFlight> flight;  // submitted, in pose order; at most one chunk per slot
  std::size_t next = 0, submitted = 0;
  Clock::time_point clock = Clock::now();
  while (next < total || !flight.empty()) {
    // Every free slot gets the next chunk, so the device solves ahead while the host measures
    // and consumes the oldest one.
    while (next < total && flight.size() < slots) {
      InFlight& f = flight.emplace_back();
      f.slot = static_cast<int>(submitted++ % slots);
      f.first = next;
      f.poses.resize(std::min(chunk, total - next));
      for (std::size_t i = 0; i < f.poses.size(); ++i) f.poses[i] = pose_at(req, next + i);
      for (const auto& solver : solvers) solver->submit(f.slot, f.poses.data(), f.poses.size());
      next += f.poses.size();
    }
    lap(clock, timings.submit_s);
    const InFlight& f = flight.front();
    const std::size_t count = f.poses.size();
    // Coverage on the host (label depth maps): measured here, it overlaps the device's solve;
    // or the device's, taken from the first solver's outcomes once collected.
    std::vector<Coverage> coverage(count, Coverage::unknown());
    if (req.coverage && !device_coverage)
      sweep::parallel_for(count, threads, [&](std::size_t i) { coverage[i] = req.coverage(f.poses[i]); });
    lap(clock, timings.host_coverage_s);
    auto take_device_coverage = [&](const std::vector<PoseOutcome>& first) {
      if (device_coverage)
        for (std::size_t i = 0; i < count; ++i) coverage[i] = first[i].coverage;
    };
    SweepChunk out;
    out.first_pose = f.first;
    out.outcomes.resize(count);
    if (req.fields) out.pressure_mpa.assign(count * m, 0.0f);
    if (req.cases.empty()) {
      solvers.front()->collect(f.slot, out.outcomes.data(), req.fields ? out.pressure_mpa.data() : nullptr);
      lap(clock, timings.collect_s);
      take_device_coverage(out.outcomes);
      for (std::size_t i = 0; i < count; ++i) fill_defaults(out.outcomes[i], coverage[i]);
    } else {
      out.case_outcomes.assign(solvers.size(), std::vector<PoseOutcome>(count));
      for (std::size_t k = 0; k < solvers.size(); ++k)
        solvers[k]->collect(f.slot, out.case_outcomes[k].data(), req.fields ? out.pressure_mpa.data() : nullptr);
      lap(clock, timings.collect_s);
      take_device_coverage(out.case_outcomes.front());
      for (std::size_t k = 0; k < solvers.size(); ++k)
        for (std::size_t i = 0; i < count; ++i) fill_defaults(out.case_outcomes[k][i], coverage[i]);
      std::vector<PoseOutcome> one(solvers.size());
      for (std::size_t i = 0; i < count; ++i) {
        for (std::size_t k = 0; k < solvers.size(); ++k) one[k] = out.case_outcomes[k][i];
        out.outcomes[i] = combine_load_cases(one, weights, req.objective);
      }
    }
    consume(out);
    if (progress) progress(f.first + count, total);
    flight.pop_front();
    lap(clock, timings.consume_s);  // with the defaults filled and the cases combined
  }
  for (const auto& solver : solvers) {
    timings.device_solve_s += solver->device_solve_s();
    timings.device_coverage_s += solver->device_coverage_s();
  }
  return timings;
}

}  // namespace coxa
