// DeviceSweep (sweep_device.hpp): tables on the device, one thread per pose.
#include <cuda_runtime.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "coxa/detail/pose_solve.hpp"
#include "cuda_check.hpp"
#include "sweep_device.hpp"

namespace coxa::cuda {

namespace {

// What every pose kernel's thread starts from: its pose, its frame and its bit sets, which are
// interleaved across poses (stride = poses) so a warp's reads of them coalesce.
struct PoseThread {
  int q;
  bool live;  // q < count; the others only help a block load its tiles
  detail::PoseFrame frame;
  detail::PoseBits bits;
};

__device__ PoseThread pose_thread(const detail::PoseTablesView& v, const double* poses, int count,
                                  std::uint32_t* bits) {
  PoseThread t;
  t.q = blockIdx.x * blockDim.x + threadIdx.x;
  t.live = t.q < count;
  const double* p = poses + static_cast<long long>(t.live ? t.q : 0) * kPoseDoubles;
  t.frame = detail::make_pose_frame(v, p, p + 9);
  const long long words = detail::bit_words(v.n);
  t.bits = detail::PoseBits{bits + t.q, bits + words * count + t.q, bits + 2 * words * count + t.q, count};
  return t;
}

__device__ float* pose_field(float* fields, const detail::PoseTablesView& v, int q) {
  return fields ? fields + static_cast<long long>(q) * v.n : nullptr;
}

// One pose per thread: weights and assembly, then the active-set iteration; its bit sets
// are interleaved across poses (stride = poses) so a warp's reads of them coalesce.
// kMinBlocks caps the registers (65536 / (128 * kMinBlocks) per thread) to trade spills for
// occupancy; the benchmark compares the variants (bench/RESULTS.md) and picks the default.
template <int kMinBlocks>
__global__ void __launch_bounds__(128, kMinBlocks)
fused_pose_kernel(detail::PoseTablesView v, const double* __restrict__ poses,
                                  int count, std::uint32_t* __restrict__ bits,
                                  detail::PoseTotals* __restrict__ totals, float* __restrict__ fields) {
  const PoseThread th = pose_thread(v, poses, count, bits);
  if (!th.live) return;
  detail::PoseSums sums;
  detail::pose_weights(v, th.frame, th.bits, true, sums, nullptr);
  detail::PoseTotals t;
  detail::pose_iterate(v, th.frame, th.bits, sums, nullptr, t, pose_field(fields, v, th.q));
  totals[th.q] = t;
}


// The weights-and-assembly pass with the triangle tables staged through shared memory: the
// block's threads (poses) load a tile of kTile rows together, coalesced, then each runs the
// shared per-triangle code (detail::group_weights) on the tile, reading it from shared memory
// through a PoseTablesView that points there. Everything else is the shared per-pose code.
constexpr int kTile = detail::kWeightsTileRows;

// One tile of the weights pass in shared memory: the stiffness rows (Khat and Kcheck), the
// geometry columns, the set keys.
struct WeightsTile {
  double k[kTile * 42];
  double geo[13][kTile];
  std::uint64_t key[kTile];
};

// Every block thread calls fn(tile view, first row, end row) for each tile of kTile rows in
// turn, the block having loaded the tile's weight tables into shared memory together
// (coalesced). need(t0, t1): whether this thread wants rows [t0, t1); a tile no thread of the
// block wants is not loaded.
template <class Need, class Fn>
__device__ void for_each_weights_tile(const detail::PoseTablesView& v, WeightsTile& tile, Need need, Fn fn) {
  const double* src[13] = {v.ox, v.oy, v.oz, v.nx, v.ny, v.nz, v.cx, v.cy, v.cz,
                           v.area_mm2, v.thickness_mm, v.radial0_mm, v.facing0};
  for (int t0 = 0; t0 < v.n; t0 += kTile) {
    const int rows = v.n - t0 < kTile ? v.n - t0 : kTile;
    const bool wanted = need(t0, t0 + rows);
    if (!__syncthreads_or(wanted)) continue;  // also: the previous tile is consumed
    for (int i = threadIdx.x; i < rows * 42; i += blockDim.x)
      tile.k[i] = v.k_hat[static_cast<long long>(t0) * v.k_row_stride + i];
    for (int i = threadIdx.x; i < 13 * rows; i += blockDim.x) {
      const int a = i / rows, r = i % rows;
      tile.geo[a][r] = src[a] ? src[a][t0 + r] : 0.0;
    }
    for (int i = threadIdx.x; i < rows; i += blockDim.x) tile.key[i] = v.set_key[t0 + i];
    __syncthreads();
    if (!wanted) continue;
    // The tile as a view: row e of the model is row e - t0 of the tile.
    detail::PoseTablesView t = v;
    t.k_hat = tile.k - static_cast<long long>(t0) * 42;
    t.k_check = t.k_hat + 21;
    t.k_row_stride = 42;
    t.ox = tile.geo[0] - t0, t.oy = tile.geo[1] - t0, t.oz = tile.geo[2] - t0;
    t.nx = tile.geo[3] - t0, t.ny = tile.geo[4] - t0, t.nz = tile.geo[5] - t0;
    t.cx = tile.geo[6] - t0, t.cy = tile.geo[7] - t0, t.cz = tile.geo[8] - t0;
    t.area_mm2 = tile.geo[9] - t0;
    t.thickness_mm = v.thickness_mm ? tile.geo[10] - t0 : nullptr;
    t.radial0_mm = tile.geo[11] - t0;
    t.facing0 = tile.geo[12] - t0;
    t.set_key = tile.key - t0;
    fn(t, t0, t0 + rows);
  }
  __syncthreads();  // the last tile is consumed before the caller reuses the shared memory
}

__device__ void tiled_pose_weights(const detail::PoseTablesView& v, const detail::PoseFrame& f,
                                   const detail::PoseBits& bits, detail::PoseSums& s, bool live,
                                   WeightsTile& tile) {
  detail::clear_sums(s);
  if (live) detail::clear_candidates(v, bits);
  for_each_weights_tile(v, tile, [&](int, int) { return live; },
                        [&](const detail::PoseTablesView& t, int e0, int e1) {
                          detail::weights_over<true>(t, f, bits, s, e0, e1, nullptr);
                        });
  if (live) detail::activate_candidates(v, bits);
}

// Whether any of rows [e0, e1) (e0 a multiple of 32) changes between the current and next set.
__device__ bool rows_change(const detail::PoseTablesView& v, const detail::PoseBits& bits, int e0, int e1) {
  std::uint32_t any = 0;
  for (int wi = e0 / 32; wi * 32 < e1; ++wi) any |= bits.active[wi * bits.stride] ^ bits.next[wi * bits.stride];
  return any != 0;
}

// kMode 0: tiled weights then the iteration (the production variant); 1: weights only (to
// split the time between the passes in the benchmark; its totals are not answers).
template <int kMode>
__global__ void __launch_bounds__(128, 4)
tiled_pose_kernel(detail::PoseTablesView v, const double* __restrict__ poses, int count,
                  std::uint32_t* __restrict__ bits, detail::PoseTotals* __restrict__ totals,
                  float* __restrict__ fields) {
  __shared__ WeightsTile tile;
  const PoseThread th = pose_thread(v, poses, count, bits);  // all threads load the tiles
  detail::PoseSums sums;
  tiled_pose_weights(v, th.frame, th.bits, sums, th.live, tile);
  if (!th.live) return;
  detail::PoseTotals t;
  if (kMode == 0) {
    detail::pose_iterate(v, th.frame, th.bits, sums, nullptr, t, pose_field(fields, v, th.q));
  } else {  // a checksum of every sum, so the compiler cannot drop any of the assembly
    t.status = detail::kPoseOk;
    double sum = 0.0;
    for (int i = 0; i < 21; ++i) sum += sums.k_move[i] + sums.k_fix[i] + sums.c_move[i] + sums.c_fix[i];
    t.peak_pressure_mpa = sum;
    t.contact_area_mm2 = sums.area;
  }
  totals[th.q] = t;
}


// The active-set passes with the block's poses in lockstep: every pass walks the table in
// tiles of kStrainTile rows that the block loads into shared memory together (coalesced),
// and each thread runs the shared step functions (detail::loop_*) of its pose on the tile.
// A pose that has finished keeps helping to load until the block's last pose is done.
constexpr int kStrainTile = detail::kStrainTileRows;  // 12 KB of strain rows per tile

__device__ detail::PoseTablesView strain_tile(const detail::PoseTablesView& v, double* b_tile, int t0,
                                              int rows) {
  __syncthreads();  // the previous tile is consumed
  for (int i = threadIdx.x; i < rows * 6; i += blockDim.x) b_tile[i] = v.b_normal[t0 * 6LL + i];
  __syncthreads();
  detail::PoseTablesView t = v;
  t.b_normal = b_tile - t0 * 6LL;
  return t;
}

// Every block thread calls fn(tile view, first row, end row) for each tile in turn.
template <class Fn>
__device__ void for_each_strain_tile(const detail::PoseTablesView& v, double* b_tile, Fn fn) {
  for (int t0 = 0; t0 < v.n; t0 += kStrainTile) {
    const int rows = v.n - t0 < kStrainTile ? v.n - t0 : kStrainTile;
    fn(strain_tile(v, b_tile, t0, rows), t0, t0 + rows);
  }
}

// kScan: decide each pass in one scan (detail::loop_scan), the block running the exact
// decision pass only when one of its poses has a strain within the tolerance of zero (the
// production variant, 7); without it, the scale and decision passes of pose_iterate's cached
// path (variant 6, kept to measure what the scan saves).
// kMinBlocks: resident blocks of 128 threads per SM the registers are capped for (4: 128 per
// thread; 6: 80). The weights tile and the strain tile share one block of shared memory.
union LockstepShared {
  WeightsTile weights;
  double b[kStrainTile * 6];
};

// kTiledUpdate: the sums move to the next set in a pass over the weights tiles (shared memory,
// the block's poses together; tiles where no pose changes a spring are skipped) instead of each
// thread reading the rows it changes from L2 (variant 8; 7 without it).
template <bool kScan, bool kTiledUpdate, int kMinBlocks>
__global__ void __launch_bounds__(128, kMinBlocks)
lockstep_pose_kernel(detail::PoseTablesView v, const double* __restrict__ poses, int count,
                     std::uint32_t* __restrict__ bits, detail::PoseTotals* __restrict__ totals,
                     float* __restrict__ fields) {
  __shared__ __align__(16) LockstepShared smem;
  double* b_tile = smem.b;
  const PoseThread th = pose_thread(v, poses, count, bits);
  const detail::PoseFrame& f = th.frame;
  const detail::PoseBits& b = th.bits;
  detail::PoseSums sums;
  tiled_pose_weights(v, f, b, sums, th.live, smem.weights);
  detail::PoseLoop L;
  detail::loop_begin(v, f, sums, th.live, L);
  while (__syncthreads_or(L.running)) {
    const bool go = L.running && detail::loop_solve(v, f, sums, L);
    bool decide = go;
    if (kScan) {
      if (go) detail::loop_scan_begin(v, sums, L);
      for_each_strain_tile(v, b_tile, [&](const detail::PoseTablesView& t, int e0, int e1) {
        if (go) detail::loop_scan(t, b, L, e0, e1);
      });
      decide = go && !detail::loop_scan_finish(v, b, L);
    } else {
      for_each_strain_tile(v, b_tile, [&](const detail::PoseTablesView& t, int e0, int e1) {
        if (go) detail::loop_scale(t, b, L, e0, e1, nullptr, nullptr);
      });
    }
    if (__syncthreads_or(decide)) {
      if (decide) detail::loop_decide_begin(v, sums, L);
      for_each_strain_tile(v, b_tile, [&](const detail::PoseTablesView& t, int e0, int e1) {
        if (decide) detail::loop_decide(t, b, L, e0, e1, nullptr, nullptr);
      });
    }
    if (!kTiledUpdate) {
      if (go) detail::loop_update(v, f, b, sums, L, nullptr);
    } else {
      const bool move = go && detail::loop_update_begin(v, b, sums, L);
      if (__syncthreads_or(move))
        for_each_weights_tile(v, smem.weights, [&](int e0, int e1) { return move && rows_change(v, b, e0, e1); },
                              [&](const detail::PoseTablesView& t, int e0, int e1) {
                                detail::loop_update_rows(t, f, b, sums, e0, e1, nullptr);
                              });
    }
  }
  detail::PoseTotals out;
  if (th.live) detail::loop_end(v, L, out);
  const bool ok = th.live && out.status == detail::kPoseOk;
  float* field = ok ? pose_field(fields, v, th.q) : nullptr;
  for_each_strain_tile(v, b_tile, [&](const detail::PoseTablesView& t, int e0, int e1) {
    if (ok) detail::loop_pressures(t, f, b, L, e0, e1, nullptr, nullptr, field);
  });
  if (!th.live) return;
  if (ok) detail::loop_totals(L, out);
  totals[th.q] = out;
}
}  // namespace

struct DeviceSweep::Impl {
  int device = 0;
  int variant = kDefaultKernelVariant;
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
                         bool fields, int kernel_variant)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.device = device;
  m.variant = kernel_variant;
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
  constexpr int kThreads = 128;
  const int blocks = static_cast<int>((count + kThreads - 1) / kThreads);
  COXA_CUDA_CHECK(cudaEventRecord(m.start, m.stream));
  switch (m.variant) {
    case 1:
      fused_pose_kernel<1><<<blocks, kThreads, 0, m.stream>>>(m.view, m.d_poses, static_cast<int>(count),
                                                              m.d_bits, m.d_totals, m.d_fields);
      break;
    case 2:
      tiled_pose_kernel<0><<<blocks, kThreads, 0, m.stream>>>(m.view, m.d_poses, static_cast<int>(count),
                                                              m.d_bits, m.d_totals, m.d_fields);
      break;
    case 3:
      tiled_pose_kernel<1><<<blocks, kThreads, 0, m.stream>>>(m.view, m.d_poses, static_cast<int>(count),
                                                              m.d_bits, m.d_totals, m.d_fields);
      break;
    case 6:
      lockstep_pose_kernel<false, false, 4><<<blocks, kThreads, 0, m.stream>>>(
          m.view, m.d_poses, static_cast<int>(count), m.d_bits, m.d_totals, m.d_fields);
      break;
    case 7:
      lockstep_pose_kernel<true, false, 4><<<blocks, kThreads, 0, m.stream>>>(
          m.view, m.d_poses, static_cast<int>(count), m.d_bits, m.d_totals, m.d_fields);
      break;
    case 8:
      lockstep_pose_kernel<true, true, 4><<<blocks, kThreads, 0, m.stream>>>(
          m.view, m.d_poses, static_cast<int>(count), m.d_bits, m.d_totals, m.d_fields);
      break;
    case 9:
      lockstep_pose_kernel<true, true, 5><<<blocks, kThreads, 0, m.stream>>>(
          m.view, m.d_poses, static_cast<int>(count), m.d_bits, m.d_totals, m.d_fields);
      break;
    case 5:
      fused_pose_kernel<5><<<blocks, kThreads, 0, m.stream>>>(m.view, m.d_poses, static_cast<int>(count),
                                                              m.d_bits, m.d_totals, m.d_fields);
      break;
    default:
      fused_pose_kernel<4><<<blocks, kThreads, 0, m.stream>>>(m.view, m.d_poses, static_cast<int>(count),
                                                              m.d_bits, m.d_totals, m.d_fields);
  }
  COXA_CUDA_CHECK(cudaGetLastError());
  COXA_CUDA_CHECK(cudaEventRecord(m.stop, m.stream));
  COXA_CUDA_CHECK(cudaMemcpyAsync(m.h_totals, m.d_totals, count * sizeof(detail::PoseTotals),
                                  cudaMemcpyDeviceToHost, m.stream));
  if (m.fields)
    COXA_CUDA_CHECK(cudaMemcpyAsync(m.h_fields, m.d_fields, count * n * sizeof(float),
                                    cudaMemcpyDeviceToHost, m.stream));
}

void DeviceSweep::wait() {
  COXA_CUDA_CHECK(cudaSetDevice(impl_->device));
  COXA_CUDA_CHECK(cudaStreamSynchronize(impl_->stream));
}

const detail::PoseTotals* DeviceSweep::totals() const { return impl_->h_totals; }
const float* DeviceSweep::fields() const { return impl_->h_fields; }
std::size_t DeviceSweep::device_bytes() const { return impl_->bytes; }

double DeviceSweep::kernel_ms() const {
  float ms = 0.0f;
  if (impl_->count == 0) return 0.0;
  COXA_CUDA_CHECK(cudaEventElapsedTime(&ms, impl_->start, impl_->stop));
  return ms;
}

}  // namespace coxa::cuda
