// One-pose solve time against triangle count (1k ... 100k): the demo's tilted, truncated
// socket under the seed load, Kawai springs, all pelvis DOFs, so the active-set loop prunes
// and re-solves as it does on real joints. Run with --benchmark_format=json.
#include <benchmark/benchmark.h>

#include "coxa/contact_solver.hpp"
#include "coxa/prepare.hpp"

namespace {

coxa::JointModel socket_with_rings(int rings) {
  coxa::AnalyticHip hip;
  hip.rings = rings;
  return coxa::prepare_from_meshes(coxa::analytic_hip_input(hip), coxa::JointSurfaceConfig{});
}

void BM_SolvePose(benchmark::State& state) {
  const coxa::JointModel model = socket_with_rings(static_cast<int>(state.range(0)));
  const coxa::MechanicsParams params = coxa::mechanics_params(coxa::Config{}, model);
  int iterations = 0;
  for (auto _ : state) {
    const coxa::ContactResult r = coxa::solve_contact(model, params);
    if (r.status != coxa::SolveStatus::ok) state.SkipWithError("solve failed");
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.peak_pressure_mpa);
  }
  state.counters["triangles"] = static_cast<double>(model.surface.size());
  state.counters["active_set_passes"] = iterations;
  state.counters["poses_per_s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}

// Rings -> triangles (6 rings^2): 13 -> 1,014; 29 -> 5,046; 58 -> 20,184; 91 -> 49,686;
// 129 -> 99,846.
BENCHMARK(BM_SolvePose)->Arg(13)->Arg(29)->Arg(58)->Arg(91)->Arg(129)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
