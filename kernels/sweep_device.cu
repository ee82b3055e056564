// DeviceSweep (sweep_device.hpp): tables on the device, one thread per pose.
#include <cuda_runtime.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pose/pose_solve.hpp"
#include "coverage_device.hpp"
#include "cuda_check.hpp"
#include "pose_tiles.cuh"
#include "sweep_device.hpp"

namespace coxa::cuda {

namespace {

// One pose per thread: weights and assembly, then the active-set iteration, each thread reading
// the tables from L2 (the reference policy: the simplest kernel, what the lockstep ones are
// checked against); its bit sets are interleaved across poses (stride = poses) so a warp's
// reads of them coalesce.
template <int kMinBlocks>
__global__ void __launch_bounds__(kThreadsPerBlock, kMinBlocks)
per_thread_pose_kernel(detail::PoseTablesView v, const double* __restrict__ poses, int count,
                       std::uint32_t* __restrict__ bits, detail::PoseTotals* __restrict__ totals,
                       float* __restrict__ fields) {
  const PoseThread th = pose_thread(v, poses, count, bits);
  if (!th.live) return;
  detail::PoseSums sums;
  detail::pose_weights(v, th.frame, th.bits, true, sums, nullptr);
  detail::PoseTotals t;
  detail::pose_iterate(v, th.frame, th.bits, sums, nullptr, t, pose_field(fields, v, th.q));
  totals[th.q] = t;
}

// The tiled weights-and-assembly pass alone (kWeightsProbe), to split the time between the
// passes in the benchmark; its totals are not answers: a checksum of every sum, so the compiler
// cannot drop any of the assembly.
__global__ void __launch_bounds__(kThreadsPerBlock, 4)
weights_timing_kernel(detail::PoseTablesView v, const double* __restrict__ poses, int count,
                      std::uint32_t* __restrict__ bits, detail::PoseTotals* __restrict__ totals, float*) {
  __shared__ WeightsTile tile;
  const PoseThread th = pose_thread(v, poses, count, bits);  // all threads load the tiles
  detail::PoseSums sums;
  tiled_pose_weights(v, th.frame, th.bits, sums, th.live, tile);
  if (!th.live) return;
  detail::PoseTotals t;
  t.status = SolveStatus::ok;
  double sum = 0.0;
  for (int i = 0; i < 21; ++i) sum += sums.k_move[i] + sums.k_fix[i] + sums.c_move[i] + sums.c_fix[i];
  t.peak_pressure_mpa = sum;
  t.contact_area_mm2 = sums.area;
  totals[th.q] = t;
}

// The active-set passes with the block's poses in lockstep (pose_tiles.cuh: lockstep_pass).
// kMinBlocks: the blocks per SM the compiler must fit (the policy's knob, kernel_policies.hpp).
template <int kMinBlocks>
__global__ void __launch_bounds__(kThreadsPerBlock, kMinBlocks)
lockstep_pose_kernel(detail::PoseTablesView v, const double* __restrict__ poses, int count,
                     std::uint32_t* __restrict__ bits, detail::PoseTotals* __restrict__ totals,
                     float* __restrict__ fields) {
  __shared__ LockstepShared smem;
  const PoseThread th = pose_thread(v, poses, count, bits);
  detail::PoseSums sums;
  tiled_pose_weights(v, th.frame, th.bits, sums, th.live, smem.weights);
  detail::PoseLoop L;
  detail::loop_begin(v, th.frame, sums, th.live, L);
  while (__syncthreads_or(L.running)) {
    const bool go = L.running && detail::loop_solve(v, th.frame, sums, L);
    lockstep_pass(v, th.frame, th.bits, sums, L, go, smem);
  }
  lockstep_finish(v, th, L, smem, totals, fields);
}

using PoseKernel = void (*)(detail::PoseTablesView, const double*, int, std::uint32_t*, detail::PoseTotals*,
                            float*);

// The kernel of policy I, its knobs read from the one table.
template <int I>
PoseKernel kernel_of_policy() {
  constexpr KernelPolicy p = kKernelPolicies[I];
  if constexpr (!p.lockstep)
    return per_thread_pose_kernel<p.min_blocks_per_sm>;
  else
    return lockstep_pose_kernel<p.min_blocks_per_sm>;
}
template <int... I>
PoseKernel kernel_of(int policy, std::integer_sequence<int, I...>) {
  PoseKernel k = nullptr;
  ((k = policy == I ? kernel_of_policy<I>() : k), ...);
  return k;
}
PoseKernel pose_kernel(int policy) {
  if (policy == kWeightsProbe) return weights_timing_kernel;
  return kernel_of(policy, std::make_integer_sequence<int, kPolicyCount>{});
}
}  // namespace

struct DeviceSweep::Impl {
  int device = 0;
  int policy = chosen_policy();
  detail::PoseTablesView view;  // device pointers
  std::size_t max_poses = 0, count = 0, bytes = 0;
  bool fields = false;
  std::vector<void*> owned;
  double* d_poses = nullptr;
  std::uint32_t* d_bits = nullptr;
  detail::PoseTotals* d_totals = nullptr;
  float* d_fields = nullptr;
  double* h_poses = nullptr;  // pinned
  detail::PoseTotals* h_totals = nullptr;
  float* h_fields = nullptr;
  cudaStream_t stream = nullptr;
  cudaEvent_t start = nullptr, stop = nullptr;
  std::unique_ptr<DeviceCoverage> coverage;  // with enable_coverage

  void* device_alloc(std::size_t n) {
    void* d = nullptr;
    COXA_CUDA_CHECK(cudaMalloc(&d, n));
    owned.push_back(d);
    bytes += n;
    return d;
  }
  template <class T>
  T* device_copy(const T* host, std::size_t n) {
    if (!host || n == 0) return nullptr;
    T* d = static_cast<T*>(device_alloc(n * sizeof(T)));
    COXA_CUDA_CHECK(cudaMemcpy(d, host, n * sizeof(T), cudaMemcpyHostToDevice));
    return d;
  }
};

DeviceSweep::DeviceSweep(int device, const detail::PoseTablesView& h, std::size_t max_poses,
                         bool fields, int policy)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (!((policy >= 0 && policy < kPolicyCount) || policy == kWeightsProbe))
    throw std::logic_error("DeviceSweep: no kernel policy " + std::to_string(policy));
  m.device = device;
  m.policy = policy;
  m.max_poses = max_poses;
  m.fields = fields;
  COXA_CUDA_CHECK(cudaSetDevice(device));
  const std::size_t n = static_cast<std::size_t>(h.n);
  detail::PoseTablesView v = h;
  // k_hat and k_check are interleaved rows of one table (k_row_stride 42): copy it whole.
  v.k_hat = m.device_copy(h.k_hat, n * static_cast<std::size_t>(h.k_row_stride));
  v.k_check = v.k_hat + (h.k_check - h.k_hat);
  v.b_normal = m.device_copy(h.b_normal, n * 6);
  v.ox = m.device_copy(h.ox, n);
  v.oy = m.device_copy(h.oy, n);
  v.oz = m.device_copy(h.oz, n);
  v.nx = m.device_copy(h.nx, n);
  v.ny = m.device_copy(h.ny, n);
  v.nz = m.device_copy(h.nz, n);
  v.cx = m.device_copy(h.cx, n);
  v.cy = m.device_copy(h.cy, n);
  v.cz = m.device_copy(h.cz, n);
  v.area_mm2 = m.device_copy(h.area_mm2, n);
  v.thickness_mm = m.device_copy(h.thickness_mm, n);
  v.radial0_mm = m.device_copy(h.radial0_mm, n);
  v.cartilage_mm = m.device_copy(h.cartilage_mm, n);  // nullptr unless the articular gap
  v.max_length_mm = m.device_copy(h.max_length_mm, n);  // nullptr unless the model has a gap
  v.facing0 = m.device_copy(h.facing0, n);
  v.set_key = m.device_copy(h.set_key, n);
  v.model_index = m.device_copy(h.model_index, n);
  m.view = v;
  const std::size_t words = static_cast<std::size_t>(detail::bit_words(h.n));
  m.d_poses = static_cast<double*>(m.device_alloc(max_poses * kPoseDoubles * sizeof(double)));
  m.d_bits = static_cast<std::uint32_t*>(m.device_alloc(3 * words * max_poses * sizeof(std::uint32_t)));
  m.d_totals = static_cast<detail::PoseTotals*>(m.device_alloc(max_poses * sizeof(detail::PoseTotals)));
  if (fields) m.d_fields = static_cast<float*>(m.device_alloc(max_poses * n * sizeof(float)));
  COXA_CUDA_CHECK(cudaMallocHost(&m.h_poses, max_poses * kPoseDoubles * sizeof(double)));
  COXA_CUDA_CHECK(cudaMallocHost(&m.h_totals, max_poses * sizeof(detail::PoseTotals)));
  if (fields) COXA_CUDA_CHECK(cudaMallocHost(&m.h_fields, max_poses * n * sizeof(float)));
  COXA_CUDA_CHECK(cudaStreamCreateWithFlags(&m.stream, cudaStreamNonBlocking));
  COXA_CUDA_CHECK(cudaEventCreate(&m.start));
  COXA_CUDA_CHECK(cudaEventCreate(&m.stop));
}

DeviceSweep::~DeviceSweep() {
  Impl& m = *impl_;
  // Destructors must not throw: errors here are ignored (the process is tearing down).
  cudaSetDevice(m.device);
  if (m.stream) cudaStreamSynchronize(m.stream);
  m.coverage.reset();
  for (void* p : m.owned) cudaFree(p);
  if (m.h_poses) cudaFreeHost(m.h_poses);
  if (m.h_totals) cudaFreeHost(m.h_totals);
  if (m.h_fields) cudaFreeHost(m.h_fields);
  if (m.start) cudaEventDestroy(m.start);
  if (m.stop) cudaEventDestroy(m.stop);
  if (m.stream) cudaStreamDestroy(m.stream);
}

void DeviceSweep::launch(const double* poses, std::size_t count) {
  Impl& m = *impl_;
  if (count > m.max_poses) throw std::logic_error("DeviceSweep::launch: chunk larger than max_poses");
  m.count = count;
  if (count == 0) return;
  COXA_CUDA_CHECK(cudaSetDevice(m.device));
  std::copy(poses, poses + count * kPoseDoubles, m.h_poses);
  COXA_CUDA_CHECK(cudaMemcpyAsync(m.d_poses, m.h_poses, count * kPoseDoubles * sizeof(double),
                                  cudaMemcpyHostToDevice, m.stream));
  const std::size_t n = static_cast<std::size_t>(m.view.n);
  if (m.fields) COXA_CUDA_CHECK(cudaMemsetAsync(m.d_fields, 0, count * n * sizeof(float), m.stream));
  const int blocks = static_cast<int>((count + kThreadsPerBlock - 1) / kThreadsPerBlock);
  COXA_CUDA_CHECK(cudaEventRecord(m.start, m.stream));
  pose_kernel(m.policy)<<<blocks, kThreadsPerBlock, 0, m.stream>>>(m.view, m.d_poses, static_cast<int>(count),
                                                                  m.d_bits, m.d_totals, m.d_fields);
  COXA_CUDA_CHECK(cudaGetLastError());
  COXA_CUDA_CHECK(cudaEventRecord(m.stop, m.stream));
  COXA_CUDA_CHECK(cudaMemcpyAsync(m.h_totals, m.d_totals, count * sizeof(detail::PoseTotals),
                                  cudaMemcpyDeviceToHost, m.stream));
  if (m.fields)
    COXA_CUDA_CHECK(cudaMemcpyAsync(m.h_fields, m.d_fields, count * n * sizeof(float),
                                    cudaMemcpyDeviceToHost, m.stream));
  // After the stop event: kernel_ms() stays the pose kernel's time.
  if (m.coverage) m.coverage->launch(m.d_poses, count, m.stream);
}

void DeviceSweep::enable_coverage(const detail::PoseCoverageView& host, int coverage_policy) {
  COXA_CUDA_CHECK(cudaSetDevice(impl_->device));
  impl_->coverage = std::make_unique<DeviceCoverage>(host, impl_->max_poses, coverage_policy);
}

double DeviceSweep::coverage_ms() const {
  if (!impl_->coverage || impl_->count == 0) return 0.0;
  COXA_CUDA_CHECK(cudaSetDevice(impl_->device));
  return impl_->coverage->kernel_ms();
}

const detail::CoverageValues* DeviceSweep::coverage() const {
  return impl_->coverage ? impl_->coverage->results() : nullptr;
}

void DeviceSweep::wait() {
  COXA_CUDA_CHECK(cudaSetDevice(impl_->device));
  COXA_CUDA_CHECK(cudaStreamSynchronize(impl_->stream));
}

const detail::PoseTotals* DeviceSweep::totals() const { return impl_->h_totals; }
const float* DeviceSweep::fields() const { return impl_->h_fields; }
std::size_t DeviceSweep::device_bytes() const {
  return impl_->bytes + (impl_->coverage ? impl_->coverage->device_bytes() : 0);
}

double DeviceSweep::kernel_ms() const {
  float ms = 0.0f;
  if (impl_->count == 0) return 0.0;
  COXA_CUDA_CHECK(cudaSetDevice(impl_->device));
  COXA_CUDA_CHECK(cudaEventElapsedTime(&ms, impl_->start, impl_->stop));
  return ms;
}

}  // namespace coxa::cuda
