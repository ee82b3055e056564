// The kernel policies of the CUDA sweep, after CUB's tuning policies: each kernel is a named set
// of knobs, and this table is the one list of them (the backend, the tests, the benchmark and
// the docs read it). The rule for the table: one reference (the simplest kernel, one thread per
// pose reading the tables from L2, what the others are checked against), the measured winner
// as the default, and at most one experimental policy under evaluation. A policy that loses is
// deleted here and in the code; what was tried, what won, on which card and commit, stays in
// bench/RESULTS.md ("Kernel policies").
// Plain C++ (no CUDA header): the host glue includes it too.
#pragma once
#include <cstddef>
#include <string_view>

namespace coxa::cuda {

enum class PolicyRole { reference, chosen, experimental };

struct KernelPolicy {
  const char* name;            // COXA_CUDA_KERNEL_POLICY picks a policy by this name
  PolicyRole role;
  int history_id;              // its variant number in bench/RESULTS.md's records
  // false: one thread per pose through detail::pose_iterate, the tables read from L2;
  // true: the block's poses in lockstep, every pass over shared-memory tiles, each pass decided
  // in one scan (detail::loop_scan), the sums moved over tiles and kept across them per group.
  bool lockstep;
  int min_blocks_per_sm;       // __launch_bounds__ occupancy at 128 threads a block (4: 128
                               // registers a thread; 3: 168): occupancy against spills
};

inline constexpr int kThreadsPerBlock = 128;

// Index of a policy table's chosen (default) row, and of a row by name (-1 if none has it).
template <class Row, std::size_t N>
constexpr int chosen_in(const Row (&table)[N]) {
  for (std::size_t i = 0; i < N; ++i)
    if (table[i].role == PolicyRole::chosen) return static_cast<int>(i);
  return -1;
}
template <class Row, std::size_t N>
constexpr int index_in(const Row (&table)[N], std::string_view name) {
  for (std::size_t i = 0; i < N; ++i)
    if (name == table[i].name) return static_cast<int>(i);
  return -1;
}

inline constexpr KernelPolicy kKernelPolicies[] = {
    {"per_thread", PolicyRole::reference, 4, false, 4},
    {"lockstep", PolicyRole::chosen, 12, true, 4},
    // lockstep_3_blocks (13: lockstep at 3 blocks per SM, 168 registers, fewer spills) lost to
    // lockstep at 1M poses on an H100 (1,161.8 against 1,015.5 ms, bench/RESULTS.md R10): the
    // kernel is latency-bound with too few eligible warps, so fewer warps cost more than the
    // spills they save. Deleted.
    // lockstep_tensor_core (15: lockstep at 3 blocks per SM, its weights pass on the FP64 tensor
    // cores) lost to lockstep at 1M poses on an H200 and was deleted (bench/RESULTS.md, R7).
};
inline constexpr int kPolicyCount = static_cast<int>(sizeof(kKernelPolicies) / sizeof(kKernelPolicies[0]));

constexpr int chosen_policy() { return chosen_in(kKernelPolicies); }
constexpr int policy_index(std::string_view name) { return index_in(kKernelPolicies, name); }
static_assert(chosen_policy() >= 0, "one policy must be the chosen default");

// The coverage kernel's policies (coverage_device.cu), under the same rule as the pose kernel's:
// COXA_CUDA_COVERAGE_POLICY picks one by name. Both run the shared per-pose code
// (src/pose/pose_coverage_view.hpp) and give the same measures to the bit on the same device.
struct CoveragePolicy {
  const char* name;
  PolicyRole role;
  // false: one thread per pose walks every direction (detail::SerialLanes); true: one warp per
  // pose, its 32 lanes on 32 consecutive area cells or scan steps (coalesced grid reads,
  // neighbouring map lookups), the sums added by a butterfly.
  bool warp_per_pose;
};

// per_warp won on an H200 (bench/RESULTS.md, R9: 6.2 against 30.9 ms at 9,801 poses, 498 against
// 521 ms over 1M poses, the same answers to the bit), so it is the default; per_thread, R8's
// kernel, stays as the reference.
inline constexpr CoveragePolicy kCoveragePolicies[] = {
    {"per_thread", PolicyRole::reference, false},
    {"per_warp", PolicyRole::chosen, true},
};
inline constexpr int kCoveragePolicyCount = static_cast<int>(sizeof(kCoveragePolicies) / sizeof(kCoveragePolicies[0]));

constexpr int chosen_coverage_policy() { return chosen_in(kCoveragePolicies); }
constexpr int coverage_policy_index(std::string_view name) { return index_in(kCoveragePolicies, name); }
static_assert(chosen_coverage_policy() >= 0, "one coverage policy must be the chosen default");

inline const char* role_name(PolicyRole r) {
  return r == PolicyRole::reference ? "reference" : r == PolicyRole::chosen ? "chosen" : "experimental";
}

}  // namespace coxa::cuda
