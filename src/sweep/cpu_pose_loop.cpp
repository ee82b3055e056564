// solve_poses_cpu (src/sweep/cpu_pose_loop.hpp): the CPU's loop over poses around the
// shared per-pose code. "batched" computes the weights of a batch of poses, assembles all of
// them with one matrix product per triangle group (W * [Khat | Kcheck], docs/sweep-math.md), then
// iterates each pose with cached weights and strains; "fused" does the whole pose in detail::
// code exactly as a thread of the GPU's lockstep kernel does.
#include <Eigen/Core>
#include <algorithm>

#include "pose/sweep_tables.hpp"
#include "sweep/cpu_pose_loop.hpp"

namespace coxa {

namespace {
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Per-thread buffers reused from call to call: a batch's weights are megabytes, and allocating
// them per batch put page faults into the pose loop. Every pass writes what it reads, so they
// need no clearing.
struct Scratch {
  RowMajor w;                       // at least poses x triangles
  std::vector<std::uint32_t> bits;  // per pose: candidate, active, next words
  std::vector<double> delta;        // one pose's strains
  std::size_t words = 0;
  detail::PoseBits bits_of(std::size_t q) {
    std::uint32_t* b = bits.data() + q * 3 * words;
    return detail::PoseBits{b, b + words, b + 2 * words, 1};
  }
};

Scratch& scratch_for(std::size_t poses, int n) {
  thread_local Scratch s;
  // Grow only: a batch's rows are the first rows of the buffer (row-major), so a short last
  // batch reuses it instead of reallocating.
  if (s.w.rows() < static_cast<Eigen::Index>(poses) || s.w.cols() != n)
    s.w.resize(std::max<Eigen::Index>(static_cast<Eigen::Index>(poses), s.w.rows()), n);
  s.words = static_cast<std::size_t>(detail::bit_words(n));
  s.bits.resize(poses * 3 * s.words);
  s.delta.resize(static_cast<std::size_t>(n));
  return s;
}
}  // namespace

void solve_poses_cpu(const SweepTables& t, CpuAssembly assembly, const std::vector<Pose>& poses,
                     std::vector<PoseOutcome>& outcomes, float* fields) {
  const detail::PoseTablesView v = t.view();
  const std::size_t np = poses.size(), n = static_cast<std::size_t>(t.n);
  const std::size_t m = t.model_index.size();  // model triangles (= n)
  outcomes.assign(np, PoseOutcome{});
  std::vector<detail::PoseFrame> frames(np);
  for (std::size_t q = 0; q < np; ++q) {
    double r[9], tr[3];
    pose_transform(poses[q], r, tr);
    frames[q] = detail::make_pose_frame(v, r, tr);
  }
  detail::PoseTotals totals;
  if (assembly == CpuAssembly::fused) {
    // What one thread of the GPU's lockstep kernel runs: no weight or strain caches, the passes
    // in its tiles, each pass decided in one scan where it can (detail::loop_scan).
    Scratch& sc = scratch_for(1, t.n);
    for (std::size_t q = 0; q < np; ++q) {
      const detail::PoseBits bits = sc.bits_of(0);
      detail::PoseSums sums;
      detail::pose_weights(v, frames[q], bits, true, sums, nullptr);
      detail::pose_iterate(v, frames[q], bits, sums, nullptr, totals, fields ? fields + q * m : nullptr,
                           nullptr, detail::kStrainTileRows);
      outcomes[q] = outcome_from_totals(totals);
    }
    return;
  }
  // Batched: weights of all poses, then the assembly products, then the iterations.
  Scratch& sc = scratch_for(np, t.n);
  Eigen::Map<RowMajor> w(sc.w.data(), static_cast<Eigen::Index>(np), t.n);
  std::vector<detail::PoseSums> sums(np);
  for (std::size_t q = 0; q < np; ++q)
    detail::pose_weights(v, frames[q], sc.bits_of(q), false, sums[q], w.row(static_cast<Eigen::Index>(q)).data());
  const Eigen::Map<const RowMajor> k(t.k_table.data(), static_cast<Eigen::Index>(n), 42);
  const Eigen::Index nm = t.n_moving, nf = static_cast<Eigen::Index>(n) - nm;
  RowMajor s_move = w.leftCols(nm) * k.topRows(nm);
  RowMajor s_fix;
  if (nf > 0) s_fix = w.rightCols(nf) * k.bottomRows(nf);
  for (std::size_t q = 0; q < np; ++q) {
    detail::PoseSums& s = sums[q];
    const auto row = static_cast<Eigen::Index>(q);
    for (int i = 0; i < 21; ++i) {
      s.k_move[i] = s_move(row, i);
      s.c_move[i] = s_move(row, 21 + i);
      s.k_fix[i] = nf > 0 ? s_fix(row, i) : 0.0;
      s.c_fix[i] = nf > 0 ? s_fix(row, 21 + i) : 0.0;
    }
    detail::pose_iterate(v, frames[q], sc.bits_of(q), s, w.row(row).data(), totals,
                         fields ? fields + q * m : nullptr, sc.delta.data());
    outcomes[q] = outcome_from_totals(totals);
  }
}

}  // namespace coxa
