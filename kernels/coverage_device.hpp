// Coverage per pose on the GPU, behind a plain C++ interface (implemented in coverage_device.cu):
// PoseCoverage's depth maps, the area grid's fixed depths and the grid itself are copied to the
// device once (some 1 MB per map at 0.5 degree bins, 1 MB of grid), then each chunk's coverage
// is measured by one GPU thread (or one warp: kCoveragePolicies) per pose running the shared per-pose code
// (src/pose/pose_coverage_view.hpp, the code PoseCoverage::at runs on the host), on the
// DeviceSweep's stream after its pose kernel, from the same pose buffer. Device memory: the
// maps, plus max_poses x sizeof(CoverageValues) (64 bytes a pose) of results.
#pragma once
#include <cstddef>
#include <memory>

#include "kernel_policies.hpp"
#include "pose/pose_coverage_view.hpp"

namespace coxa::cuda {

class DeviceCoverage {
 public:
  // host: the view with host pointers (PoseCoverage::view()); the current device is used.
  // policy: an index into kCoveragePolicies.
  DeviceCoverage(const detail::PoseCoverageView& host, std::size_t max_poses,
                 int policy = chosen_coverage_policy());
  ~DeviceCoverage();
  DeviceCoverage(const DeviceCoverage&) = delete;
  DeviceCoverage& operator=(const DeviceCoverage&) = delete;

  // Queues the coverage of `count` poses at device_poses (kPoseDoubles each, on the device) and
  // the copy of the results to pinned host memory on `stream` (a cudaStream_t); returns at once.
  void launch(const double* device_poses, std::size_t count, void* stream);
  // Valid once the stream has been synchronised after launch().
  const detail::CoverageValues* results() const;
  std::size_t device_bytes() const;
  double kernel_ms() const;  // the last launch's coverage kernel (CUDA events), once synchronised

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coxa::cuda
