// DeviceCoverage (coverage_device.hpp): the coverage maps on the device, one thread or one warp
// per pose (kCoveragePolicies, kernel_policies.hpp).
#include <cuda_runtime.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "cuda_check.hpp"
#include "coverage_device.hpp"
#include "kernel_policies.hpp"
#include "pose/pose_coverage_view.hpp"
#include "sweep_device.hpp"

namespace coxa::cuda {

namespace {

// One pose per thread through the shared code (the per_thread policy). The area loop reads the
// grid's directions, weights and fixed depths at the same index in every thread of a warp
// (broadcasts); the fragment map lookups of 32 poses land anywhere in the map.
__global__ void __launch_bounds__(kThreadsPerBlock)
coverage_thread_kernel(detail::PoseCoverageView v, const double* __restrict__ poses, int count,
                       detail::CoverageValues* __restrict__ out) {
  const int q = blockIdx.x * blockDim.x + threadIdx.x;
  if (q >= count) return;
  const double* p = poses + static_cast<std::size_t>(q) * kPoseDoubles;
  out[q] = detail::pose_coverage(v, p, p + 9);
}

constexpr unsigned kFullWarp = 0xffffffffu;

// A warp's 32 lanes as the scans' and sums' lanes (coverage_scan.hpp, SerialLanes's contract):
// the 32 directions of a block evaluated at once, the answers gathered by a ballot; the area
// cells strided over the lanes (cell e on lane e mod 32, in grid order: SerialLanes's partial
// sums) and the partials added by a butterfly, which adds them in SerialLanes's pairing (IEEE
// addition commutes), so every lane ends with the host's sums to the bit.
struct WarpLanes {
  int lane;
  template <typename F>
  __device__ __forceinline__ std::uint32_t mask(const F& covered_at_lane) const {
    return __ballot_sync(kFullWarp, covered_at_lane(lane));
  }
  template <typename CoveredAt>
  __device__ __forceinline__ detail::AreaSums sum_cells(const detail::CoverageGridView& g,
                                                        const CoveredAt& covered_at) const {
    detail::AreaSums s;
    for (std::int64_t e = lane; e < g.size; e += detail::coverage_lanes)
      if (covered_at(e) >= 0) detail::add_cell(g, e, s);
    for (int off = detail::coverage_lanes / 2; off > 0; off /= 2) {
      s.head += __shfl_xor_sync(kFullWarp, s.head, off);
      s.anterior += __shfl_xor_sync(kFullWarp, s.anterior, off);
      s.posterior += __shfl_xor_sync(kFullWarp, s.posterior, off);
    }
    return s;
  }
};

// One pose per warp (the per_warp policy): every lane takes every branch of the scans (their
// decisions come from ballots, the same on every lane), so the warp stays converged.
__global__ void __launch_bounds__(kThreadsPerBlock)
coverage_warp_kernel(detail::PoseCoverageView v, const double* __restrict__ poses, int count,
                     detail::CoverageValues* __restrict__ out) {
  static_assert(kThreadsPerBlock % detail::coverage_lanes == 0, "whole warps per block");
  const int q = static_cast<int>((blockIdx.x * static_cast<unsigned>(blockDim.x) + threadIdx.x) / detail::coverage_lanes);
  if (q >= count) return;  // a whole warp leaves together
  const int lane = static_cast<int>(threadIdx.x % detail::coverage_lanes);
  const double* p = poses + static_cast<std::size_t>(q) * kPoseDoubles;
  const detail::CoverageValues c = detail::pose_coverage(v, p, p + 9, WarpLanes{lane});
  if (lane == 0) out[q] = c;
}

}  // namespace

struct DeviceCoverage::Impl {
  detail::PoseCoverageView view;  // device pointers
  std::size_t max_poses = 0, bytes = 0;
  std::vector<void*> owned;
  detail::CoverageValues* d_out = nullptr;
  detail::CoverageValues* h_out = nullptr;  // pinned
  int policy = chosen_coverage_policy();
  cudaEvent_t start = nullptr, stop = nullptr;
  bool timed = false;  // an event pair was recorded by the last launch

  template <class T>
  T* device_copy(const T* host, std::size_t n) {
    if (!host || n == 0) throw std::logic_error("DeviceCoverage: an empty coverage array");
    void* d = nullptr;
    COXA_CUDA_CHECK(cudaMalloc(&d, n * sizeof(T)));
    owned.push_back(d);
    bytes += n * sizeof(T);
    COXA_CUDA_CHECK(cudaMemcpy(d, host, n * sizeof(T), cudaMemcpyHostToDevice));
    return static_cast<T*>(d);
  }
};

DeviceCoverage::DeviceCoverage(const detail::PoseCoverageView& h, std::size_t max_poses, int policy)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (policy < 0 || policy >= kCoveragePolicyCount)
    throw std::logic_error("DeviceCoverage: no coverage policy " + std::to_string(policy));
  m.policy = policy;
  m.max_poses = max_poses;
  const auto bins = static_cast<std::size_t>(h.n_theta * h.n_phi);
  const auto cells = static_cast<std::size_t>(h.grid.size);
  detail::PoseCoverageView v = h;
  v.fixed = m.device_copy(h.fixed, bins);
  v.fragment = m.device_copy(h.fragment, bins);
  v.grid_fixed = m.device_copy(h.grid_fixed, cells);
  if (h.grid_clearance_deg) v.grid_clearance_deg = m.device_copy(h.grid_clearance_deg, cells);
  v.grid.dirs = m.device_copy(h.grid.dirs, 3 * cells);
  v.grid.w_head = m.device_copy(h.grid.w_head, cells);
  v.grid.w_anterior = m.device_copy(h.grid.w_anterior, cells);
  v.grid.w_posterior = m.device_copy(h.grid.w_posterior, cells);
  m.view = v;
  void* d = nullptr;
  COXA_CUDA_CHECK(cudaMalloc(&d, max_poses * sizeof(detail::CoverageValues)));
  m.owned.push_back(d);
  m.bytes += max_poses * sizeof(detail::CoverageValues);
  m.d_out = static_cast<detail::CoverageValues*>(d);
  COXA_CUDA_CHECK(cudaMallocHost(&m.h_out, max_poses * sizeof(detail::CoverageValues)));
  COXA_CUDA_CHECK(cudaEventCreate(&m.start));
  COXA_CUDA_CHECK(cudaEventCreate(&m.stop));
}

DeviceCoverage::~DeviceCoverage() {
  // Destructors must not throw: errors here are ignored (the owner synchronised its stream).
  for (void* p : impl_->owned) cudaFree(p);
  if (impl_->h_out) cudaFreeHost(impl_->h_out);
  if (impl_->start) cudaEventDestroy(impl_->start);
  if (impl_->stop) cudaEventDestroy(impl_->stop);
}

void DeviceCoverage::launch(const double* device_poses, std::size_t count, void* stream) {
  Impl& m = *impl_;
  if (count > m.max_poses) throw std::logic_error("DeviceCoverage::launch: chunk larger than max_poses");
  m.timed = false;
  if (count == 0) return;
  const auto s = static_cast<cudaStream_t>(stream);
  const bool warp = kCoveragePolicies[m.policy].warp_per_pose;
  const std::size_t threads = warp ? count * detail::coverage_lanes : count;
  const int blocks = static_cast<int>((threads + kThreadsPerBlock - 1) / kThreadsPerBlock);
  COXA_CUDA_CHECK(cudaEventRecord(m.start, s));
  if (warp)
    coverage_warp_kernel<<<blocks, kThreadsPerBlock, 0, s>>>(m.view, device_poses, static_cast<int>(count), m.d_out);
  else
    coverage_thread_kernel<<<blocks, kThreadsPerBlock, 0, s>>>(m.view, device_poses, static_cast<int>(count), m.d_out);
  COXA_CUDA_CHECK(cudaGetLastError());
  COXA_CUDA_CHECK(cudaEventRecord(m.stop, s));
  m.timed = true;
  COXA_CUDA_CHECK(cudaMemcpyAsync(m.h_out, m.d_out, count * sizeof(detail::CoverageValues),
                                  cudaMemcpyDeviceToHost, s));
}

const detail::CoverageValues* DeviceCoverage::results() const { return impl_->h_out; }
std::size_t DeviceCoverage::device_bytes() const { return impl_->bytes; }

double DeviceCoverage::kernel_ms() const {
  if (!impl_->timed) return 0.0;
  float ms = 0.0f;
  COXA_CUDA_CHECK(cudaEventElapsedTime(&ms, impl_->start, impl_->stop));
  return ms;
}

}  // namespace coxa::cuda
