// Where a GPU thread's work goes, measured on the CPU: the per-pose code a lockstep GPU thread
// runs (src/pose/pose_loop.hpp, the steps of pose_iterate with the GPU's tile
// sizes) timed step by step on one core - the weights-and-assembly pass, the scan passes (the
// one-scan decision and its rare second decision), the updates of the stiffness sums and the
// pressures - as milliseconds per pose and shares of the whole. The GPU runs the same
// operations, so the shares say which step to make cheaper next (bench/RESULTS.md). Args:
// rings of the analytic socket (58: 20,184 triangles; smoke 13), poses per grid side.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

#include "coxa/config.hpp"
#include "pose/pose_solve.hpp"
#include "coxa/osteotomy.hpp"
#include "coxa/prepare.hpp"
#include "coxa/sweep.hpp"
#include "pose/sweep_tables.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct StageSeconds {
  double weights = 0, solve = 0, scan = 0, update = 0, pressures = 0;
  long passes = 0, changes = 0;
};

// One pose through the steps of detail::pose_iterate (no cache, the GPU's tiles), each timed.
void time_one_pose(const coxa::detail::PoseTablesView& v, const coxa::detail::PoseFrame& f,
                   const coxa::detail::PoseBits& b, StageSeconds& t) {
  namespace d = coxa::detail;
  const int scan_tile = d::kStrainTileRows, sums_tile = d::kWeightsTileRows;
  d::PoseSums s;
  auto t0 = Clock::now();
  d::pose_weights(v, f, b, true, s, nullptr);
  auto t1 = Clock::now();
  t.weights += seconds_between(t0, t1);
  d::PoseLoop L;
  d::loop_begin(v, f, s, true, L);
  while (true) {
    t0 = Clock::now();
    const bool go = L.running && d::loop_solve(v, f, s, L);
    t1 = Clock::now();
    t.solve += seconds_between(t0, t1);
    if (!go) break;
    ++t.passes;
    d::loop_scan_begin(v, s, L);
    for (int e0 = 0; e0 < v.n; e0 += scan_tile) d::loop_scan(v, b, L, e0, std::min(v.n, e0 + scan_tile));
    if (!d::loop_scan_finish(v, b, L)) {
      d::loop_decide_begin(v, s, L);
      for (int e0 = 0; e0 < v.n; e0 += scan_tile)
        d::loop_decide(v, b, L, e0, std::min(v.n, e0 + scan_tile), nullptr, nullptr);
    }
    const auto t2 = Clock::now();
    t.scan += seconds_between(t1, t2);
    t.changes += L.tally.changes;
    if (d::loop_update_begin(v, b, s, L))
      for (int e0 = 0; e0 < v.n; e0 += sums_tile)
        d::loop_update_rows(v, f, b, s, L.rebuild, e0, std::min(v.n, e0 + sums_tile), nullptr);
    t.update += seconds_between(t2, Clock::now());
  }
  d::PoseTotals out;
  d::loop_end(v, L, out);
  if (out.status != coxa::SolveStatus::ok) return;
  t0 = Clock::now();
  for (int e0 = 0; e0 < v.n; e0 += scan_tile)
    d::loop_pressures(v, f, b, L, e0, std::min(v.n, e0 + scan_tile), nullptr, nullptr, nullptr);
  t.pressures += seconds_between(t0, Clock::now());
}

void BM_PoseStages(benchmark::State& state) {
  coxa::AnalyticHip hip;
  hip.rings = static_cast<int>(state.range(0));
  const coxa::JointModel model = coxa::prepare_from_meshes(coxa::analytic_hip_input(hip), coxa::JointSurfaceConfig{});
  coxa::Cut cut;
  cut.center_mm = Eigen::Vector3d(1.0, -1.0, 1.0);  // as the GPU benchmark: every gap changes
  const coxa::Fragment fragment = coxa::cut_fragment(model, nullptr, cut);
  const coxa::MechanicsParams params = coxa::mechanics_params(coxa::Config{}, model);
  const coxa::SweepTables tables = coxa::build_sweep_tables(model, fragment, params, coxa::JointSurfaceConfig{});
  const coxa::detail::PoseTablesView v = tables.view();
  const int words = coxa::detail::bit_words(v.n);
  std::vector<std::uint32_t> bits(3 * static_cast<std::size_t>(words));
  const coxa::detail::PoseBits b{bits.data(), bits.data() + words, bits.data() + 2 * words, 1};
  const auto side = static_cast<int>(state.range(1));
  StageSeconds t;
  long poses = 0;
  for (auto _ : state) {
    for (int ia = 0; ia < side; ++ia)
      for (int il = 0; il < side; ++il) {
        coxa::Pose pose;
        pose.anterior_deg = -10.0 + 40.0 * ia / side;
        pose.lateral_deg = -10.0 + 40.0 * il / side;
        double r[9], tr[3];
        coxa::pose_transform(pose, r, tr);
        time_one_pose(v, coxa::detail::make_pose_frame(v, r, tr), b, t);
        ++poses;
      }
  }
  const double whole = t.weights + t.solve + t.scan + t.update + t.pressures;
  const double per_pose_ms = 1e3 / static_cast<double>(std::max(1L, poses));
  state.counters["triangles"] = v.n;
  state.counters["passes_per_pose"] = static_cast<double>(t.passes) / static_cast<double>(std::max(1L, poses));
  state.counters["changes_per_pose"] = static_cast<double>(t.changes) / static_cast<double>(std::max(1L, poses));
  state.counters["weights_ms_per_pose"] = t.weights * per_pose_ms;
  state.counters["solve_ms_per_pose"] = t.solve * per_pose_ms;
  state.counters["scan_ms_per_pose"] = t.scan * per_pose_ms;
  state.counters["update_ms_per_pose"] = t.update * per_pose_ms;
  state.counters["pressures_ms_per_pose"] = t.pressures * per_pose_ms;
  state.counters["weights_share"] = whole > 0 ? t.weights / whole : 0.0;
  state.counters["scan_share"] = whole > 0 ? t.scan / whole : 0.0;
  state.counters["update_share"] = whole > 0 ? t.update / whole : 0.0;
  state.counters["pressures_share"] = whole > 0 ? t.pressures / whole : 0.0;
}

BENCHMARK(BM_PoseStages)
    ->Args({13, 2})   // smoke: 1k triangles, 4 poses
    ->Args({58, 8})   // 20,184 triangles, 64 poses
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
