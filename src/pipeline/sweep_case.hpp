// One sweep of one model, start to finish: read model.h5, cut the fragment, solve every pose
// of the configured grid on the chosen backend, stream /sweep into `out_path` (temp name,
// renamed when complete), find the optimum. Shared by `coxa sweep`, `coxa demo` and
// `coxa cohort`, so all three write the same file.
#pragma once
#include <cstddef>
#include <functional>
#include <cstdint>
#include <string>
#include <vector>

#include "io/json_writer.hpp"
#include "coxa/backend.hpp"
#include "coxa/config.hpp"
#include "coxa/contact_solver.hpp"
#include "coxa/coverage.hpp"
#include "coxa/coverage_limits.hpp"
#include "coxa/optimum.hpp"
#include "coxa/pose_grid.hpp"
#include "pipeline/sweep_robust.hpp"

namespace coxa::pipeline {

enum class ProgressStyle { none, log_lines, bar };

struct SweepCaseRequest {
  std::string model_path, out_path;
  Config config;                    // resolved; the grid is sweep_grid(config.sweep)
  std::string backend = "auto";     // auto | cpu | cuda
  bool fields = false;              // store every pose's pressure map
  std::size_t chunk_poses = 1024;   // poses solved and written per chunk (memory bound)
  int threads = 0;                  // CPU threads, 0 = all cores
  ProgressStyle progress = ProgressStyle::log_lines;
  std::string command = "sweep";    // written to the file's `command` attribute
};

// One load case of a sweep with several (load.cases): its peak at the optimum and unmoved.
struct LoadCasePeaks {
  std::string name, preset;
  double weight = 1.0, magnitude_n = 0;
  double optimum_peak_pressure_mpa = 0;   // NaN without an optimum or where the case failed
  double baseline_peak_pressure_mpa = 0;  // the unmoved pose, solve_pose_direct; NaN if failed
  std::string baseline_status;
};

struct SweepCaseResult {
  SweepOptimum optimum;
  ContactResult baseline;           // the unmoved pose (direct solve); with load cases its
                                    // totals are the cases combined, its maps the case of the
                                    // highest peak
  std::vector<LoadCasePeaks> load_cases;  // empty for a one-load sweep
  std::string objective;            // load.objective's name when there are cases
  Coverage baseline_coverage;       // NaN without a label volume or a pelvis surface
  Coverage model_coverage;          // the pre-operative coverage stored in the model
  bool lce_limit_applied = false;   // false without coverage per pose or without an LCE limit
  CoverageLimits limits;            // the coverage limits applied (config.optimum widened)
  Admissibility admissibility;      // per pose: within every limit, or the first one broken
  Coverage optimum_coverage;        // every measure at the optimum (NaN when none was found)
  std::size_t poses = 0, failed_poses = 0;
  double seconds = 0;
  // Where the seconds went: before the sweep (model read, fragment cut, coverage maps, the
  // unmoved pose), the grid's sweep (its own split in `sweep`), and after it (optimum, robust
  // optimum with its local sweeps, the file's last datasets).
  double setup_s = 0, sweep_s = 0, after_s = 0;
  SweepTimings sweep;
  std::string backend, device;      // what solved it
  double reduction_pct = 0;         // 100 (baseline - optimum) / baseline; NaN if either is missing
  PoseGrid grid;                                  // every axis of the sweep, in order
  std::vector<double> anterior_deg, lateral_deg;  // the grid's anterior and lateral axes
  std::vector<std::uint8_t> low_pressure_zone;    // per pose, the grid's flat order
  RobustPlan robust;  // the robust optimum and the refined grid optimum (pipeline/sweep_robust.hpp)
};

// The optimum as the --json summaries print it (pose, peak, LCE); empty when none was found.
// With `grid`, also every other motion the grid sweeps (axial_deg, medial_mm, ...) and, for an
// N-D grid, the pose's flat index; with `coverage`, every coverage measure under "coverage".
JsonObject optimum_json(const SweepOptimum& optimum, const PoseGrid* grid = nullptr,
                        const Coverage* coverage = nullptr);
// The limits applied: per measure {min, max, unit, applied, poses_ruled_out}, or null.
JsonObject limits_json(const CoverageLimits& limits, const Admissibility& admissibility);

// The seconds of a result as --json prints them ("timings_s").
JsonObject timings_json(const SweepCaseResult& result);

// Throws ConfigError / InputError / IoError / BackendUnavailable; a pose that fails is recorded
// in the file and counted, never thrown.
SweepCaseResult run_sweep_case(const SweepCaseRequest& request);

}  // namespace coxa::pipeline
