// The weights-and-assembly pass on the FP64 tensor cores (the lockstep_tensor_core policy): the stiffness sums of a
// block's poses are the product W (poses x rows) . Khat (rows x 42) of docs/sweep-math.md, taken
// tile by tile with warp matrix multiply-accumulates (WMMA, 8 x 8 x 4 doubles) instead of 42
// multiply-adds per row on every thread. Each thread still computes its pose's weights, area
// moments, candidate bits and set hash with the shared per-triangle code (detail::weights_rows
// without assembly), in the same order as every other path; only the stiffness sums are added
// in another order (the tensor cores' own), so they agree with the CPU's to rounding, not bit
// for bit. Device code only; needs sm_80 or newer.
#pragma once
#include <cuda_runtime.h>
#include <mma.h>

#include <cstddef>
#include <cstdint>

#include "pose/pose_solve.hpp"
#include "pose_tiles.cuh"

namespace coxa::cuda {

// Rows of a weights tile per matrix step (four k-steps of 4); a warp stages its 32 poses'
// weights for them in shared memory (the WMMA operand A).
constexpr int kMmaRows = 16;
// The 42 stiffness columns (Khat then Kcheck) as six 8-wide tiles: columns 42..47 read on into
// the next row and land in output columns that are dropped.
constexpr int kMmaColTiles = 6;

// The last row's columns 42..47 are read from what follows the stiffness rows in the tile.
static_assert(offsetof(WeightsTile, geo) == sizeof(double) * kTile * 42 &&
                  sizeof(WeightsTile) >= sizeof(double) * (kTile * 42 + 6),
              "the WMMA operand B of the last tile row reads 6 doubles past the stiffness rows, into geo");

struct MmaStage {
  double w[4][32 * kMmaRows];  // per warp: its poses' weights, pose-major (ldm kMmaRows)
};

namespace mma = nvcuda::wmma;
using MmaAcc = mma::fragment<mma::accumulator, 8, 8, 4, double>;

// Adds the warp's accumulated products to each lane's pose sums (k: columns 0..20, c: 21..41)
// and clears them; the staging area carries one column tile at a time.
__device__ inline void mma_flush(MmaAcc (&acc)[4][kMmaColTiles], double* stage, double* k, double* c) {
  const int lane = threadIdx.x & 31;
#pragma unroll
  for (int nt = 0; nt < kMmaColTiles; ++nt) {
    __syncwarp();
#pragma unroll
    for (int mt = 0; mt < 4; ++mt) mma::store_matrix_sync(stage + mt * 8 * 8, acc[mt][nt], 8, mma::mem_row_major);
    __syncwarp();
#pragma unroll
    for (int i = 0; i < 8; ++i) {
      const int col = nt * 8 + i;
      const double x = stage[lane * 8 + i];
      if (col < 21) k[col] += x;
      else if (col < 42) c[col - 21] += x;
    }
#pragma unroll
    for (int mt = 0; mt < 4; ++mt) mma::fill_fragment(acc[mt][nt], 0.0);
  }
  __syncwarp();
}

// acc += W (the warp's 32 x kMmaRows weights) . Khat rows [r0, r0 + kMmaRows) of the tile.
__device__ inline void mma_accumulate(MmaAcc (&acc)[4][kMmaColTiles], const double* w_stage, const double* k_tile,
                                      int r0) {
  mma::fragment<mma::matrix_a, 8, 8, 4, double, mma::row_major> a[4];
  mma::fragment<mma::matrix_b, 8, 8, 4, double, mma::row_major> b;
#pragma unroll
  for (int ks = 0; ks < kMmaRows / 4; ++ks) {
#pragma unroll
    for (int mt = 0; mt < 4; ++mt) mma::load_matrix_sync(a[mt], w_stage + mt * 8 * kMmaRows + ks * 4, kMmaRows);
#pragma unroll
    for (int nt = 0; nt < kMmaColTiles; ++nt) {
      mma::load_matrix_sync(b, k_tile + (r0 + ks * 4) * 42 + nt * 8, 42);
#pragma unroll
      for (int mt = 0; mt < 4; ++mt) mma::mma_sync(acc[mt][nt], a[mt], b, acc[mt][nt]);
    }
  }
}

// One thread's weights of tile rows [r0, r0 + kMmaRows) (tile row r = model row e0 + r), those
// of group `fixed_group` only (the other group's rows, and rows past e1, weigh 0 here): staged
// for the matrix step, and the moments, set and candidate bits added by the shared code
// (detail::weights_rows without assembly, writing each weight into the stage).
__device__ inline void mma_stage_weights(const detail::PoseTablesView& t, const detail::PoseFrame& f,
                                         const detail::PoseBits& bits, bool live, bool fixed_group, int e0,
                                         int e1, int r0, double* w_row, detail::GroupSums& g) {
  for (int r = 0; r < kMmaRows; ++r) w_row[r] = 0.0;
  const int first = e0 + r0, end = first + kMmaRows < e1 ? first + kMmaRows : e1;
  const int lo = fixed_group && first < t.n_moving ? t.n_moving : first;
  const int hi = !fixed_group && end > t.n_moving ? t.n_moving : end;
  if (live && lo < hi)
    detail::weights_rows<false>(t, fixed_group ? f.head_fixed : f.head_moving, lo, hi, g, bits.candidate,
                                bits.stride, w_row - first);
}

// The weights pass of tiled_pose_weights with the stiffness sums from the tensor cores.
__device__ inline void mma_pose_weights(const detail::PoseTablesView& v, const detail::PoseFrame& f,
                                        const detail::PoseBits& bits, detail::PoseSums& s, bool live,
                                        WeightsTile& tile, MmaStage& stage) {
  detail::clear_sums(s);
  if (live) detail::clear_candidates(v, bits);
  // Rows past a partial tile are read (times a zero weight): no uninitialised NaN may be there.
  // (The first use of the block's shared memory in the kernel: no barrier is needed before it.)
  for (int i = threadIdx.x; i < kTile * 42; i += blockDim.x) tile.k[i] = 0.0;
  MmaAcc acc[4][kMmaColTiles];
#pragma unroll
  for (int mt = 0; mt < 4; ++mt)
#pragma unroll
    for (int nt = 0; nt < kMmaColTiles; ++nt) mma::fill_fragment(acc[mt][nt], 0.0);
  double* w_stage = stage.w[threadIdx.x >> 5];
  double* w_row = w_stage + (threadIdx.x & 31) * kMmaRows;
  detail::GroupSums g;
  detail::clear_group(g);
  bool fixed = false;  // the walk has reached the fixed rows
  for_each_weights_tile(v, tile, [](int, int) { return true; },
                        [&](const detail::PoseTablesView& t, int e0, int e1) {
                          for (int r0 = 0; r0 < e1 - e0; r0 += kMmaRows) {
                            const int s1 = e0 + r0 + kMmaRows < e1 ? e0 + r0 + kMmaRows : e1;
                            if (!fixed && s1 > v.n_moving) {  // the moving group ends in these rows
                              if (e0 + r0 < v.n_moving) {
                                mma_stage_weights(t, f, bits, live, false, e0, e1, r0, w_row, g);
                                __syncwarp();
                                mma_accumulate(acc, w_stage, tile.k, r0);
                              }
                              mma_flush(acc, w_stage, s.k_move, s.c_move);
                              detail::flush_group(g, false, s.k_move, s.c_move, s.first_move, s.gap_move, s);
                              detail::clear_group(g);
                              fixed = true;
                            }
                            __syncwarp();  // the previous step has read the staged weights
                            mma_stage_weights(t, f, bits, live, fixed, e0, e1, r0, w_row, g);
                            __syncwarp();
                            mma_accumulate(acc, w_stage, tile.k, r0);
                          }
                        });
  if (fixed) {
    mma_flush(acc, w_stage, s.k_fix, s.c_fix);
    detail::flush_group(g, false, s.k_fix, s.c_fix, s.first_fix, s.gap_fix, s);
  } else {
    mma_flush(acc, w_stage, s.k_move, s.c_move);
    detail::flush_group(g, false, s.k_move, s.c_move, s.first_move, s.gap_move, s);
  }
  if (live) detail::activate_candidates(v, bits);
}

}  // namespace coxa::cuda
