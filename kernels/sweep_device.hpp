// The GPU half of the CUDA sweep backend, behind a plain C++ interface (implemented in
// sweep_device.cu) so the host glue (cuda_backend.cpp) includes no CUDA header and the .cu
// includes no Eigen. One DeviceSweep per GPU: the model's triangle tables are copied once,
// then chunks of poses are solved with one GPU thread per pose running the shared per-pose
// code (src/pose/pose_solve.hpp).
#pragma once
#include <cstddef>
#include <memory>

#include "pose/pose_coverage_view.hpp"
#include "pose/pose_solve.hpp"
#include "kernel_policies.hpp"

namespace coxa::cuda {

// Doubles per pose in the pose buffer: the rotation (row-major 3x3) then the translation.
inline constexpr int kPoseDoubles = 12;
// kWeightsProbe (in place of a policy index) times the tiled weights pass alone, for the
// benchmark: its totals are not answers.
inline constexpr int kWeightsProbe = -2;  // not -1: policy_index says "no such policy" with that

class DeviceSweep {
 public:
  // host: the tables with host pointers; max_poses: the largest chunk; fields: also return
  // every pose's pressure map (max_poses x n floats on the device and in pinned host memory).
  // policy: an index into kKernelPolicies (kernel_policies.hpp), or kWeightsProbe.
  DeviceSweep(int device, const detail::PoseTablesView& host, std::size_t max_poses, bool fields,
              int policy = chosen_policy());
  ~DeviceSweep();
  DeviceSweep(const DeviceSweep&) = delete;
  DeviceSweep& operator=(const DeviceSweep&) = delete;

  // Queues the copy of `count` poses (kPoseDoubles each), the kernel and the copies back on
  // this device's stream; returns at once. totals()/fields() are valid after wait().
  void launch(const double* poses, std::size_t count);
  void wait();
  const detail::PoseTotals* totals() const;
  // Copies PoseCoverage's maps (host pointers, coverage_device.hpp) to this GPU once; every
  // launch() then also measures each pose's coverage after the pose kernel, on the same stream.
  // coverage_policy: an index into kCoveragePolicies.
  void enable_coverage(const detail::PoseCoverageView& host, int coverage_policy = chosen_coverage_policy());
  const detail::CoverageValues* coverage() const;  // count of them after wait(); nullptr if not enabled
  const float* fields() const;  // count x n, model triangle order; nullptr without fields
  double kernel_ms() const;     // the last chunk's pose kernel time (CUDA events)
  double coverage_ms() const;   // the last chunk's coverage kernel time; 0 without coverage
  std::size_t device_bytes() const;  // device memory held (bounded by max_poses)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coxa::cuda
