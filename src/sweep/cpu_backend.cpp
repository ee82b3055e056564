// The CPU backend: each chunk solved when the driver collects it, spread over all cores, by
// one of the request's formulations (include/coxa/sweep.hpp): "batched" and "fused" through
// the sweep tables (solve_poses_cpu), "direct" through posed_model + solve_contact per pose.
#include <fmt/format.h>

#include <algorithm>
#include <exception>
#include <vector>

#include "coxa/backend.hpp"
#include "sweep/backend_detail.hpp"
#include "pose/sweep_tables.hpp"
#include "sweep/cpu_pose_loop.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa::detail {

namespace {

class CpuPoseSolver final : public PoseSolver {
 public:
  CpuPoseSolver(const SweepRequest& request, int threads)
      : req_(request), threads_(threads), direct_(request.formulation == "direct"),
        assembly_(request.formulation == "fused" ? CpuAssembly::fused : CpuAssembly::batched) {
    if (!direct_) tables_ = build_sweep_tables(*req_.model, req_.fragment, req_.params, req_.joint_surface);
  }
  int slots() const override { return 1; }
  void submit(int, const Pose* poses, std::size_t count) override {
    poses_ = poses;
    count_ = count;
  }
  void collect(int, PoseOutcome* outcomes, float* fields) override {
    if (direct_)
      solve_direct(outcomes, fields);
    else
      solve_tables(outcomes, fields);
  }

 private:
  void solve_tables(PoseOutcome* outcomes, float* fields) const {
    constexpr std::size_t kBatch = 32;  // poses per product: amortises reading the tables
    const std::size_t m = req_.model->surface.size();
    const std::size_t batches = (count_ + kBatch - 1) / kBatch;
    sweep::parallel_for(batches, threads_, [&](std::size_t b) {
      const std::size_t lo = b * kBatch, hi = std::min(count_, lo + kBatch);
      const std::vector<Pose> poses(poses_ + lo, poses_ + hi);
      std::vector<PoseOutcome> solved;
      solve_poses_cpu(tables_, assembly_, poses, solved, fields ? fields + lo * m : nullptr);
      std::copy(solved.begin(), solved.end(), outcomes + lo);
    });
  }

  void solve_direct(PoseOutcome* outcomes, float* fields) const {
    const std::size_t m = req_.model->surface.size();
    sweep::parallel_for(count_, threads_, [&](std::size_t i) {
      PoseOutcome& o = outcomes[i];
      try {
        const ContactResult r =
            solve_pose_direct(*req_.model, req_.fragment, req_.params, req_.joint_surface, poses_[i]);
        o.status = r.status;
        o.iterations = r.iterations;
        o.peak_pressure_mpa = r.peak_pressure_mpa;
        o.mean_pressure_mpa = r.mean_pressure_mpa;
        o.contact_area_mm2 = r.contact_area_mm2;
        o.ambiguous_springs = r.ambiguous_springs;
        if (fields && r.status == SolveStatus::ok)
          for (std::size_t e = 0; e < m; ++e) fields[i * m + e] = static_cast<float>(r.pressure_mpa[e]);
      } catch (const std::exception&) {
        // One bad pose never stops a sweep: it is recorded as a failed solve.
        o = PoseOutcome{};
        o.status = SolveStatus::singular;
      }
    });
  }

  const SweepRequest& req_;
  int threads_;
  bool direct_;
  CpuAssembly assembly_;
  SweepTables tables_;
  const Pose* poses_ = nullptr;
  std::size_t count_ = 0;
};

class CpuBackend final : public Backend {
 public:
  explicit CpuBackend(int threads) : threads_(sweep::resolve_threads(threads)) {}
  std::string name() const override { return "cpu"; }
  std::string device() const override { return fmt::format("cpu ({} threads)", threads_); }
  int host_threads() const override { return threads_; }
  std::unique_ptr<PoseSolver> pose_solver(const SweepRequest& request, std::size_t) override {
    return std::make_unique<CpuPoseSolver>(request, threads_);
  }

 private:
  int threads_;
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend(int threads) {
  return std::make_unique<CpuBackend>(threads);
}

}  // namespace coxa::detail
