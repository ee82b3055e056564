// The CPU's loop over poses around the shared per-pose code (cpu_pose_loop.cpp).
#pragma once
#include <vector>

#include "coxa/model_types.hpp"
#include "coxa/sweep.hpp"
#include "pose/sweep_tables.hpp"

namespace coxa {

// How the CPU assembles a pose's first stiffness: "batched" = one matrix product W * K for a
// batch of poses (docs/sweep-math.md), "fused" = summed per pose while the weights are computed
// (the code the GPU runs). Both then iterate with detail::pose_iterate.
enum class CpuAssembly { batched, fused };

// Solves `poses` on the calling thread; outcomes are filled in and, when fields is non-null
// (poses.size() x model triangles, zeroed), each pose's pressure map. A failed pose's totals are
// left as the loop ends them (zeros); the sweep driver gives it its NaN.
void solve_poses_cpu(const SweepTables& tables, CpuAssembly assembly,
                     const std::vector<Pose>& poses, std::vector<PoseOutcome>& outcomes,
                     float* fields);

}  // namespace coxa
