// The robust optimum's worst-case map and choice (robust_worst_case + find_robust_optimum) over
// a grid of anterior x lateral x axial rotations, in nanoseconds per pose and per
// (pose, neighbour) pair. Args: poses per anterior/lateral side, axial values, radius in deg,
// the step in millidegrees, threads (0: every core, robust_worst_case's default; 1: one). The size is 51/21/4/1000: -10..40 x -10..40 x -10..10 at 1 deg,
// 54,621 poses, 257 neighbours a pose; 1001/1/4/50 is bench_sweep_e2e.sh's 1M-pose grid (0.05 deg,
// 20,081 neighbours). BM_RobustOptimumOffsetList is the map by the offset list, every offset a
// pose (what robust_worst_case did before its lines of sliding maxima), side by side.
// Seeded random objective (its values do not change the cost). bench/RESULTS.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "coxa/robust_optimum.hpp"

namespace {

struct Case {
  coxa::GridShape shape;
  coxa::RobustRadius radius;
  std::vector<double> peak;
  std::vector<std::int32_t> status;
};

Case make_case(const benchmark::State& state) {
  const auto side = static_cast<std::size_t>(state.range(0));
  const auto axial = static_cast<std::size_t>(state.range(1));
  const double step = static_cast<double>(state.range(3)) / 1000.0;
  Case c{{{side, side, axial},
          {step, step, step},
          {coxa::AxisKind::rotation_deg, coxa::AxisKind::rotation_deg, coxa::AxisKind::rotation_deg}},
         {static_cast<double>(state.range(2)), 2.0},
         {},
         {}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> peak_mpa(1.0, 20.0);
  c.peak.resize(c.shape.poses());
  for (double& v : c.peak) v = peak_mpa(rng);
  c.status.assign(c.peak.size(), 0);
  return c;
}

void report(benchmark::State& state, const Case& c, std::size_t neighbours) {
  const auto poses = static_cast<double>(c.shape.poses());
  state.counters["poses"] = poses;
  state.counters["neighbours"] = static_cast<double>(neighbours);
  state.counters["ns_per_pose"] = benchmark::Counter(
      poses * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["ns_per_pair"] =
      benchmark::Counter(poses * static_cast<double>(neighbours) * 1e-9,
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_RobustOptimum(benchmark::State& state) {
  const Case c = make_case(state);
  std::size_t neighbours = 0;
  for (auto _ : state) {
    const coxa::RobustMap map =
        coxa::robust_worst_case(c.shape, c.radius, c.peak, c.status, static_cast<int>(state.range(4)));
    const coxa::RobustOptimum best = coxa::find_robust_optimum(map, c.peak, c.status, nullptr);
    neighbours = map.neighbours;
    benchmark::DoNotOptimize(best.index);
  }
  report(state, c, neighbours);
}
BENCHMARK(BM_RobustOptimum)
    ->Args({11, 3, 4, 1000, 0})   // smoke
    ->Args({51, 21, 4, 1000, 1})  // the 54,621-pose grid, one thread and every core
    ->Args({51, 21, 4, 1000, 0})
    ->Args({1001, 1, 4, 50, 1})   // the 1M-pose grid of bench_sweep_e2e.sh
    ->Args({1001, 1, 4, 50, 0})
    ->Unit(benchmark::kMillisecond);

// The offset list, every neighbour of every interior pose (no edge handling: the timing only).
void BM_RobustOptimumOffsetList(benchmark::State& state) {
  const Case c = make_case(state);
  const std::vector<int> offsets = coxa::neighbourhood_offsets(c.shape, c.radius);
  const std::size_t n = c.shape.extent.size(), count = offsets.size() / n;
  std::vector<std::ptrdiff_t> stride(n, 1), delta(count, 0);
  for (std::size_t i = n; i-- > 1;) stride[i - 1] = stride[i] * static_cast<std::ptrdiff_t>(c.shape.extent[i]);
  std::ptrdiff_t lo = 0, hi = 0;
  for (std::size_t o = 0; o < count; ++o) {
    for (std::size_t i = 0; i < n; ++i) delta[o] += offsets[o * n + i] * stride[i];
    lo = std::min(lo, delta[o]);
    hi = std::max(hi, delta[o]);
  }
  std::vector<double> worst(c.peak.size(), -std::numeric_limits<double>::infinity());
  for (auto _ : state) {
    for (std::ptrdiff_t p = -lo; p + hi < static_cast<std::ptrdiff_t>(c.peak.size()); ++p) {
      double w = worst[static_cast<std::size_t>(p)];
      for (std::size_t o = 0; o < count; ++o) w = std::max(w, c.peak[static_cast<std::size_t>(p + delta[o])]);
      worst[static_cast<std::size_t>(p)] = w;
    }
    benchmark::DoNotOptimize(worst.data());
  }
  report(state, c, count);
}
BENCHMARK(BM_RobustOptimumOffsetList)
    ->Args({51, 21, 4, 1000})
    ->Args({1001, 1, 4, 50})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
