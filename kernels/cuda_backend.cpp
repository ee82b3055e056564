// The CUDA backend: the sweep on every visible GPU. The triangle tables are built once on the
// host (the same build_sweep_tables the CPU backend uses) and copied to each GPU; each chunk
// of poses is split over the GPUs, one thread per pose running the shared per-pose code. Two
// slots per GPU form a pipeline: while the GPUs solve chunk k + 1 the host measures coverage
// for it and hands chunk k (and its pressure maps) to the consumer, which writes HDF5.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "coxa/backend.hpp"
#include "coxa/error.hpp"
#include "coxa/sweep_tables.hpp"
#include "device_info.hpp"
#include "sweep/parallel_for.hpp"
#include "sweep_device.hpp"

namespace coxa::detail {

namespace {

// Without pressure maps a pose costs the GPU 40 bytes of results and 12 bytes per 32
// triangles of bit sets, so chunks are made large enough to fill every GPU regardless of the
// host's chunk (which bounds the memory of the maps when they are asked for).
constexpr std::size_t kMinDeviceChunk = 1 << 17;

// COXA_CUDA_KERNEL_VARIANT picks a kernel variant (kernels/sweep_device.hpp) for benchmarks
// and tests; unset, the default chosen by the benchmark.
int kernel_variant() {
  const char* env = std::getenv("COXA_CUDA_KERNEL_VARIANT");
  if (!env || !*env) return cuda::kDefaultKernelVariant;
  const int v = std::atoi(env);
  if (!cuda::is_kernel_variant(v)) {
    std::string known;  // from the one list of variants (sweep_device.hpp)
    for (int k = 0; k < 64; ++k)
      if (cuda::is_kernel_variant(k)) known += (known.empty() ? "" : ", ") + std::to_string(k);
    throw ConfigError(fmt::format("COXA_CUDA_KERNEL_VARIANT = '{}'; expected one of {}", env, known));
  }
  return v;
}

class CudaBackend final : public Backend {
 public:
  explicit CudaBackend(int threads)
      : devices_(cuda::device_count()), threads_(sweep::resolve_threads(threads)) {
    device_ = devices_ == 1 ? cuda::device_name(0)
                            : fmt::format("{} x {}", devices_, cuda::device_name(0));
  }
  std::string name() const override { return "cuda"; }
  std::string device() const override { return device_; }

  // Single analyses are milliseconds of host work: they run on the host, with the same code.
  std::vector<ContactResult> solve_batch(const JointModel& model,
                                         const std::vector<MechanicsParams>& params) override {
    return solve_batch_on_host(model, params, threads_);
  }

  void sweep(const SweepRequest& req, const ChunkConsumer& consume,
             const ProgressCallback& progress) override;

 private:
  int devices_;
  int threads_;
  std::string device_;
};

void CudaBackend::sweep(const SweepRequest& req, const ChunkConsumer& consume,
                        const ProgressCallback& progress) {
  if (!req.model) throw ConfigError("sweep: no model");
  if (req.formulation == "direct")
    spdlog::info("backend cuda: formulation 'direct' is the CPU reference; the GPU runs the fused per-pose code");
  const std::size_t na = req.anterior_deg.size(), nl = req.lateral_deg.size();
  const std::size_t total = na * nl;
  const std::size_t m = req.model->surface.size();
  const std::size_t chunk = req.fields ? std::max<std::size_t>(1, req.chunk_poses)
                                       : std::max(req.chunk_poses, kMinDeviceChunk);
  const SweepTables tables = build_sweep_tables(*req.model, req.fragment, req.params, req.joint_surface);
  const PoseTablesView host_view = tables.view();
  const int gpus = std::max(1, devices_);
  const std::size_t per_gpu = (std::min(chunk, total) + static_cast<std::size_t>(gpus) - 1) /
                              static_cast<std::size_t>(gpus);
  // slots[s][g]: slot s (double buffering) on GPU g.
  std::vector<std::unique_ptr<cuda::DeviceSweep>> slots[2];
  for (auto& slot : slots)
    for (int g = 0; g < gpus; ++g)
      slot.push_back(std::make_unique<cuda::DeviceSweep>(g, host_view, std::max<std::size_t>(1, per_gpu),
                                                         req.fields, kernel_variant()));
  spdlog::info("backend cuda: {} GPU(s), chunks of {} poses, {:.1f} MiB of device memory per GPU",
               gpus, chunk, 2.0 * static_cast<double>(slots[0][0]->device_bytes()) / (1 << 20));

  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> pose_buffer;
  struct InFlight {
    std::size_t first = 0, count = 0;
    std::vector<Pose> poses;
  };
  auto start = [&](int s, std::size_t first) {
    InFlight f;
    f.first = first;
    f.count = std::min(chunk, total - first);
    f.poses.resize(f.count);
    pose_buffer.assign(f.count * cuda::kPoseDoubles, 0.0);
    for (std::size_t i = 0; i < f.count; ++i) {
      const std::size_t flat = first + i;
      f.poses[i].anterior_deg = req.anterior_deg[flat / nl];
      f.poses[i].lateral_deg = req.lateral_deg[flat % nl];
      pose_transform(f.poses[i], pose_buffer.data() + i * cuda::kPoseDoubles,
                     pose_buffer.data() + i * cuda::kPoseDoubles + 9);
    }
    for (int g = 0; g < gpus; ++g) {
      const std::size_t lo = std::min(f.count, static_cast<std::size_t>(g) * per_gpu);
      const std::size_t hi = std::min(f.count, lo + per_gpu);
      slots[s][static_cast<std::size_t>(g)]->launch(pose_buffer.data() + lo * cuda::kPoseDoubles, hi - lo);
    }
    return f;
  };
  auto finish = [&](int s, const InFlight& f) {
    SweepChunk out;
    out.first_pose = f.first;
    out.outcomes.resize(f.count);
    // Coverage is host work (label depth maps); it overlaps the GPUs' solve of this chunk.
    if (req.coverage)
      sweep::parallel_for(f.count, threads_, [&](std::size_t i) {
        out.outcomes[i].coverage = req.coverage(f.poses[i]);
      });
    if (req.fields) out.pressure_mpa.resize(f.count * m);
    for (int g = 0; g < gpus; ++g) {
      cuda::DeviceSweep& d = *slots[s][static_cast<std::size_t>(g)];
      d.wait();
      const std::size_t lo = std::min(f.count, static_cast<std::size_t>(g) * per_gpu);
      const std::size_t hi = std::min(f.count, lo + per_gpu);
      for (std::size_t i = lo; i < hi; ++i) {
        const Coverage c = out.outcomes[i].coverage;
        out.outcomes[i] = outcome_from_totals(d.totals()[i - lo]);
        out.outcomes[i].coverage = req.coverage ? c : Coverage{nan, nan, nan, nan};
      }
      if (req.fields) std::copy(d.fields(), d.fields() + (hi - lo) * m, out.pressure_mpa.begin() + static_cast<std::ptrdiff_t>(lo * m));
    }
    consume(out);
    if (progress) progress(f.first + f.count, total);
  };
  if (total == 0) return;
  InFlight current = start(0, 0);
  int slot = 0;
  while (true) {
    const std::size_t next_first = current.first + current.count;
    InFlight next;
    const bool more = next_first < total;
    if (more) next = start(1 - slot, next_first);
    finish(slot, current);
    if (!more) break;
    current = std::move(next);
    slot = 1 - slot;
  }
}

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
  return std::make_unique<CudaBackend>(threads);
}

}  // namespace coxa::detail
