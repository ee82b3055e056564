// The block-level machinery of the GPU's lockstep pose kernels (sweep_device.cu, the lockstep
// kernel policies of kernel_policies.hpp): each thread's pose, the triangle
// tables staged through shared memory in tiles that the block loads together, and one
// active-set pass and the final pressures of a block's poses in lockstep. Device code only.
#pragma once
#include <cuda_runtime.h>

#include <cstdint>

#include "pose/pose_solve.hpp"
#include "sweep_device.hpp"

namespace coxa::cuda {

// What every pose kernel's thread starts from: its pose, its frame and its bit sets, which are
// interleaved across poses (stride = poses) so a warp's reads of them coalesce.
struct PoseThread {
  int q;
  bool live;  // q < count; the others only help a block load its tiles
  detail::PoseFrame frame;
  detail::PoseBits bits;
};

// Pose q's three bit sets in a chunk of `count` poses: candidate, active and next, each set's
// words interleaved across the poses.
__device__ inline detail::PoseBits pose_bits(const detail::PoseTablesView& v, std::uint32_t* bits, int count, int q) {
  const long long words = detail::bit_words(v.n);
  return detail::PoseBits{bits + q, bits + words * count + q, bits + 2 * words * count + q, count};
}

__device__ inline detail::PoseFrame pose_frame(const detail::PoseTablesView& v, const double* poses, int q) {
  const double* p = poses + static_cast<long long>(q) * kPoseDoubles;
  return detail::make_pose_frame(v, p, p + 9);
}

__device__ inline PoseThread pose_thread(const detail::PoseTablesView& v, const double* poses, int count,
                                  std::uint32_t* bits) {
  PoseThread t;
  t.q = blockIdx.x * blockDim.x + threadIdx.x;
  t.live = t.q < count;
  t.frame = pose_frame(v, poses, t.live ? t.q : 0);
  t.bits = pose_bits(v, bits, count, t.q);
  return t;
}

__device__ inline float* pose_field(float* fields, const detail::PoseTablesView& v, int q) {
  return fields ? fields + static_cast<long long>(q) * v.n : nullptr;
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

// The weights pass over shared-memory tiles: one group's local sums are kept across the tiles
// and added when the group ends (detail::GroupWalk), so the pose's sums are not touched inside
// the tile loops.
__device__ inline void tiled_pose_weights(const detail::PoseTablesView& v, const detail::PoseFrame& f,
                                          const detail::PoseBits& bits, detail::PoseSums& s, bool live,
                                          WeightsTile& tile) {
  detail::clear_sums(s);
  if (live) detail::clear_candidates(v, bits);
  detail::GroupWalk walk;
  detail::walk_begin(walk);
  for_each_weights_tile(v, tile, [&](int, int) { return live; },
                        [&](const detail::PoseTablesView& t, int e0, int e1) {
                          detail::walk_weights(t, f, bits, s, walk, e0, e1);
                        });
  if (live) detail::walk_end(walk, s);
  if (live) detail::activate_candidates(v, bits);
}


// The active-set passes with the block's poses in lockstep: every pass walks the table in
// tiles of kStrainTile rows that the block loads into shared memory together (coalesced),
// and each thread runs the shared step functions (detail::loop_*) of its pose on the tile.
// A pose that has finished keeps helping to load until the block's last pose is done.
constexpr int kStrainTile = detail::kStrainTileRows;  // 12 KB of strain rows per tile

__device__ inline detail::PoseTablesView strain_tile(const detail::PoseTablesView& v, double* b_tile, int t0,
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

// The weights tile and the strain tile share one block of shared memory.
union __align__(32) LockstepShared {
  WeightsTile weights;
  double b[kStrainTile * 6];
};


// The decision half of one active-set pass of the block's poses after their solve (go: this
// pose has a new solution): the next set in one scan (detail::loop_scan), the block running the
// exact decision pass only when a pose needs it (a strain within the tolerance).
__device__ inline void lockstep_decide(const detail::PoseTablesView& v, const detail::PoseBits& b,
                                       const detail::PoseSums& sums, detail::PoseLoop& L, bool go,
                                       LockstepShared& smem) {
  double* b_tile = smem.b;
  if (go) detail::loop_scan_begin(v, sums, L);
  for_each_strain_tile(v, b_tile, [&](const detail::PoseTablesView& t, int e0, int e1) {
    if (go) detail::loop_scan(t, b, L, e0, e1);
  });
  const bool decide = go && !detail::loop_scan_finish(v, b, L);
  if (__syncthreads_or(decide)) {
    if (decide) detail::loop_decide_begin(v, sums, L);
    for_each_strain_tile(v, b_tile, [&](const detail::PoseTablesView& t, int e0, int e1) {
      if (decide) detail::loop_decide(t, b, L, e0, e1, nullptr, nullptr);
    });
  }
}

// One active-set pass of the block's poses after their solve: the decision (lockstep_decide),
// then the sums move to the next set over shared-memory tiles (tiles where no pose of the block
// changes a spring are skipped), one group's local sums kept across the tiles.
__device__ inline void lockstep_pass(const detail::PoseTablesView& v, const detail::PoseFrame& f,
                                     const detail::PoseBits& b, detail::PoseSums& sums, detail::PoseLoop& L,
                                     bool go, LockstepShared& smem) {
  lockstep_decide(v, b, sums, L, go, smem);
  const bool move = go && detail::loop_update_begin(v, b, sums, L);
  detail::GroupWalk walk;
  detail::walk_begin(walk);
  if (__syncthreads_or(move))
    for_each_weights_tile(v, smem.weights,
                          [&](int e0, int e1) { return move && detail::rows_to_move(b, L.rebuild, e0, e1); },
                          [&](const detail::PoseTablesView& t, int e0, int e1) {
                            detail::walk_update(t, f, b, sums, L.rebuild, walk, e0, e1);
                          });
  if (move) detail::walk_end(walk, sums);
}

// After the block's last pass: each live pose's status, pressures (and map) and totals.
__device__ inline void lockstep_finish(const detail::PoseTablesView& v, const PoseThread& th, detail::PoseLoop& L,
                                       LockstepShared& smem, detail::PoseTotals* totals, float* fields) {
  detail::PoseTotals out;
  if (th.live) detail::loop_end(v, L, out);
  const bool ok = th.live && out.status == SolveStatus::ok;
  float* field = ok ? pose_field(fields, v, th.q) : nullptr;
  for_each_strain_tile(v, smem.b, [&](const detail::PoseTablesView& t, int e0, int e1) {
    if (ok) detail::loop_pressures(t, th.frame, th.bits, L, e0, e1, nullptr, nullptr, field);
  });
  if (!th.live) return;
  if (ok) detail::loop_totals(L, out);
  totals[th.q] = out;
}

}  // namespace coxa::cuda
