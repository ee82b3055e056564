// The GPU half of the CUDA sweep backend, behind a plain C++ interface (implemented in
// sweep_device.cu) so the host glue (cuda_backend.cpp) includes no CUDA header and the .cu
// includes no Eigen. One DeviceSweep per GPU: the model's triangle tables are copied once,
// then chunks of poses are solved with one GPU thread per pose running the shared per-pose
// code (include/coxa/detail/pose_solve.hpp).
#pragma once
#include <cstddef>
#include <memory>

#include "coxa/detail/pose_solve.hpp"

namespace coxa::cuda {

// Doubles per pose in the pose buffer: the rotation (row-major 3x3) then the translation.
inline constexpr int kPoseDoubles = 12;
// Kernel variants (bench/RESULTS.md compares them): 1, 4, 5: the per-thread kernel with at
// least that many resident blocks of 128 threads per SM (registers unlimited, <= 128, <= 102);
// 2: the weights pass staged through shared memory tiles, then the same iteration;
// 3: the tiled weights pass alone (timing only: its totals are not answers);
// 6: the tiled weights pass, then the active-set passes with the block's poses in lockstep
// and every pass's strain rows staged through shared memory (a scale pass and a decision pass);
// 7: as 6, each pass decided in one scan (detail::loop_scan); 8: as 7, the sums moved to the
// next set in a pass over shared-memory tiles too; 9: as 8, registers capped for 5 blocks;
// 10: as 8 with cuSOLVER's batched potrf/potrs solving each pass's systems between kernel
// launches (sweep_cusolver.hpp; synchronous per chunk); 11: as 8 with the stiffness sums added
// in two walks over each tile (21 accumulators at a time; the same additions); 12: as 8 with a
// group's sums kept across the tiles (the pose's sums untouched inside the tile loops).
inline constexpr int kDefaultKernelVariant = 8;  // the fastest in bench/RESULTS.md

class DeviceSweep {
 public:
  // host: the tables with host pointers; max_poses: the largest chunk; fields: also return
  // every pose's pressure map (max_poses x n floats on the device and in pinned host memory).
  DeviceSweep(int device, const detail::PoseTablesView& host, std::size_t max_poses, bool fields,
              int kernel_variant = kDefaultKernelVariant);
  ~DeviceSweep();
  DeviceSweep(const DeviceSweep&) = delete;
  DeviceSweep& operator=(const DeviceSweep&) = delete;

  // Queues the copy of `count` poses (kPoseDoubles each), the kernel and the copies back on
  // this device's stream; returns at once. totals()/fields() are valid after wait().
  void launch(const double* poses, std::size_t count);
  void wait();
  const detail::PoseTotals* totals() const;
  const float* fields() const;  // count x n, model triangle order; nullptr without fields
  double kernel_ms() const;     // the last chunk's kernel time (CUDA events)
  std::size_t device_bytes() const;  // device memory held (bounded by max_poses)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coxa::cuda
