// The CPU backend: independent solves spread over all cores with the shared per-pose code.
#include <fmt/format.h>

#include "coxa/backend.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa::detail {

namespace {
class CpuBackend final : public Backend {
 public:
  explicit CpuBackend(int threads) : threads_(sweep::resolve_threads(threads)) {}
  std::string name() const override { return "cpu"; }
  std::string device() const override { return fmt::format("cpu ({} threads)", threads_); }
  std::vector<ContactResult> solve_batch(const JointModel& model,
                                         const std::vector<MechanicsParams>& params) override {
    return solve_batch_on_host(model, params, threads_);
  }
  void sweep(const SweepRequest& request, const ChunkConsumer& consume,
             const ProgressCallback& progress) override {
    SweepRequest r = request;
    r.threads = threads_;
    run_sweep_cpu(r, consume, progress);
  }

 private:
  int threads_;
};
}  // namespace

std::vector<ContactResult> solve_batch_on_host(const JointModel& model,
                                               const std::vector<MechanicsParams>& params,
                                               int threads) {
  std::vector<ContactResult> out(params.size());
  sweep::parallel_for(params.size(), threads,
                      [&](std::size_t i) { out[i] = solve_contact(model, params[i]); });
  return out;
}

std::unique_ptr<Backend> make_cpu_backend(int threads) {
  return std::make_unique<CpuBackend>(threads);
}

}  // namespace coxa::detail
