// The CUDA backend: chunks of poses solved on every visible GPU. The triangle tables are built
// once on the host (the same build_sweep_tables the CPU backend uses) and copied to each GPU;
// each chunk is split over the GPUs, one thread per pose running the shared per-pose code.
// Two slots per GPU let the sweep driver (src/sweep/sweep_driver.cpp) pipeline: while the GPUs
// solve chunk k + 1 the host hands chunk k (and its pressure maps) to the consumer, which
// writes HDF5. When the request carries the coverage maps (SweepRequest::device_coverage), each
// GPU also measures every pose's coverage after the pose kernel (coverage_device.hpp) and the
// host measures none.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "coxa/backend.hpp"
#include "sweep/backend_detail.hpp"
#include "coxa/error.hpp"
#include "coxa/pose_coverage.hpp"
#include "geometry/coverage_measures.hpp"
#include "pose/pose_coverage_view.hpp"
#include "pose/sweep_tables.hpp"
#include "device_info.hpp"
#include "sweep/parallel_for.hpp"
#include "sweep_device.hpp"

namespace coxa::detail {

namespace {

// Without pressure maps a pose costs the GPU 40 bytes of results and 12 bytes per 32
// triangles of bit sets, so chunks are made large enough to fill every GPU regardless of the
// host's chunk (which bounds the memory of the maps when they are asked for).
constexpr std::size_t kMinDeviceChunk = 1 << 17;

// A policy by the name in `env` (COXA_CUDA_KERNEL_POLICY, COXA_CUDA_COVERAGE_POLICY), for
// benchmarks and tests; unset, the table's chosen one (the measured winner).
template <class Row, std::size_t N>
int policy_from_env(const char* env, const Row (&table)[N]) {
  const char* value = std::getenv(env);
  if (!value || !*value) return cuda::chosen_in(table);
  const int p = cuda::index_in(table, value);
  if (p < 0) {
    std::string known;  // from the one table of policies
    for (const Row& k : table) known += (known.empty() ? "" : ", ") + std::string(k.name);
    throw ConfigError(fmt::format("{} = '{}'; expected one of {}", env, value, known));
  }
  return p;
}

int kernel_policy() { return policy_from_env("COXA_CUDA_KERNEL_POLICY", cuda::kKernelPolicies); }
int coverage_policy() { return policy_from_env("COXA_CUDA_COVERAGE_POLICY", cuda::kCoveragePolicies); }

// Two slots (double buffering) of one DeviceSweep per part; a chunk is split evenly over the
// parts, part g on GPU devices[g] (every visible GPU once; a test may name one GPU several times,
// so the split and the merge run on a machine with one).
class CudaPoseSolver final : public PoseSolver {
 public:
  CudaPoseSolver(const SweepRequest& req, const std::vector<int>& devices, std::size_t max_poses)
      : tables_(build_sweep_tables(*req.model, req.fragment, req.params, req.joint_surface)),
        parts_(static_cast<int>(devices.size())),
        per_part_((max_poses + static_cast<std::size_t>(parts_) - 1) / static_cast<std::size_t>(parts_)),
        m_(req.model->surface.size()),
        coverage_(req.coverage && req.device_coverage) {
    if (req.formulation == "direct")
      spdlog::info("backend cuda: formulation 'direct' is the CPU reference; the GPU runs the fused per-pose code");
    const PoseTablesView host_view = tables_.view();
    for (auto& slot : slots_)
      for (int g = 0; g < parts_; ++g)
        slot.push_back(std::make_unique<cuda::DeviceSweep>(devices[static_cast<std::size_t>(g)], host_view,
                                                           std::max<std::size_t>(1, per_part_),
                                                           req.fields, kernel_policy()));
    if (coverage_) {
      const PoseCoverageView maps = req.device_coverage->view();  // host pointers, copied per GPU
      const int policy = coverage_policy();
      for (auto& slot : slots_)
        for (auto& d : slot) d->enable_coverage(maps, policy);
    }
    spdlog::info("backend cuda: {} part(s), chunks of {} poses, {:.1f} MiB of device memory per part{}",
                 parts_, max_poses, 2.0 * static_cast<double>(slots_[0][0]->device_bytes()) / (1 << 20),
                 coverage_ ? ", coverage per pose on the GPU" : "");
  }
  int slots() const override { return 2; }
  bool measures_coverage() const override { return coverage_; }

  void submit(int s, const Pose* poses, std::size_t count) override {
    counts_[s] = count;
    pose_buffer_.assign(count * cuda::kPoseDoubles, 0.0);  // launch copies it before returning
    for (std::size_t i = 0; i < count; ++i)
      pose_transform(poses[i], pose_buffer_.data() + i * cuda::kPoseDoubles,
                     pose_buffer_.data() + i * cuda::kPoseDoubles + 9);
    for (int g = 0; g < parts_; ++g) {
      const auto [lo, hi] = share(g, count);
      slots_[s][static_cast<std::size_t>(g)]->launch(pose_buffer_.data() + lo * cuda::kPoseDoubles, hi - lo);
    }
  }

  void collect(int s, PoseOutcome* outcomes, float* fields) override {
    for (int g = 0; g < parts_; ++g) {
      cuda::DeviceSweep& d = *slots_[s][static_cast<std::size_t>(g)];
      d.wait();
      solve_s_ += d.kernel_ms() / 1e3;
      coverage_s_ += d.coverage_ms() / 1e3;
      const auto [lo, hi] = share(g, counts_[s]);
      for (std::size_t i = lo; i < hi; ++i) outcomes[i] = outcome_from_totals(d.totals()[i - lo]);
      if (coverage_)
        for (std::size_t i = lo; i < hi; ++i) outcomes[i].coverage = to_coverage(d.coverage()[i - lo]);
      if (fields) std::copy(d.fields(), d.fields() + (hi - lo) * m_, fields + lo * m_);
    }
  }
  double device_solve_s() const override { return solve_s_; }
  double device_coverage_s() const override { return coverage_s_; }

 private:
  // Part g's poses [lo, hi) of a chunk of `count`.
  std::pair<std::size_t, std::size_t> share(int g, std::size_t count) const {
    const std::size_t lo = std::min(count, static_cast<std::size_t>(g) * per_part_);
    return {lo, std::min(count, lo + per_part_)};
  }

  SweepTables tables_;
  int parts_;
  std::size_t per_part_, m_;
  bool coverage_;  // each pose's coverage from the GPU
  std::vector<std::unique_ptr<cuda::DeviceSweep>> slots_[2];  // slots_[s][g]: slot s of part g
  std::size_t counts_[2] = {0, 0};
  std::vector<double> pose_buffer_;
  double solve_s_ = 0, coverage_s_ = 0;  // the kernels' event times of the chunks collected
};

class CudaBackend final : public Backend {
 public:
  CudaBackend(int threads, std::vector<int> devices)
      : devices_(std::move(devices)), threads_(sweep::resolve_threads(threads)) {
    device_ = devices_.size() == 1 ? cuda::device_name(devices_[0])
                                   : fmt::format("{} x {}", devices_.size(), cuda::device_name(devices_[0]));
  }
  std::string name() const override { return "cuda"; }
  std::string device() const override { return device_; }
  int host_threads() const override { return threads_; }
  std::size_t chunk_poses(const SweepRequest& req) const override {
    return req.fields ? std::max<std::size_t>(1, req.chunk_poses) : std::max(req.chunk_poses, kMinDeviceChunk);
  }
  std::unique_ptr<PoseSolver> pose_solver(const SweepRequest& req, std::size_t max_poses) override {
    return std::make_unique<CudaPoseSolver>(req, devices_, max_poses);
  }

 private:
  std::vector<int> devices_;  // the GPU of each part of a chunk
  int threads_;
  std::string device_;
};

}  // namespace

bool cuda_device_present() { return cuda::device_count() > 0; }

std::string cuda_status_text() {
  const int n = cuda::device_count();
  if (n == 0)
    return fmt::format("built with CUDA, but no CUDA device is visible ({})",
                       cuda::runtime_error_text());
  return fmt::format("{} CUDA device(s), first: {}", n, cuda::device_name(0));
}

std::unique_ptr<Backend> make_cuda_backend(int threads) {
  if (!cuda_device_present())
    throw BackendUnavailable("backend 'cuda' requested, but " + cuda_status_text() +
                             "; use --backend cpu or auto");
  std::vector<int> every;
  for (int g = 0; g < cuda::device_count(); ++g) every.push_back(g);
  return std::make_unique<CudaBackend>(threads, every);
}

std::unique_ptr<Backend> make_cuda_backend_on(int threads, const std::vector<int>& devices) {
  if (!cuda_device_present())
    throw BackendUnavailable("backend 'cuda' requested, but " + cuda_status_text());
  const int n = cuda::device_count();
  if (devices.empty()) throw ConfigError("cuda backend: no GPU named; expected at least one device index");
  for (int d : devices)
    if (d < 0 || d >= n)
      throw ConfigError(fmt::format("cuda backend: GPU {}; expected an index in [0, {})", d, n));
  return std::make_unique<CudaBackend>(threads, devices);
}

}  // namespace coxa::detail
