// The sweep as matrix products (../shared/design/sweep-math.md): element matrices computed
// once per model about the rotation centre o with unit thickness, carried to every pose by
// K(pose) = T [sum_e w_e Khat_e] T^T, T = blockdiag(R, R), w_e = active_e / h_e(pose). The
// assembly of a chunk of poses is one product W (P x N) * Khat (N x 21); the normal strains of
// all triangles are B0 (N x 6) * V (6 x P) with V = T^T U.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "coxa/osteotomy.hpp"
#include "coxa/sweep.hpp"

namespace coxa {

struct SweepTables {
  using Rows21 = Eigen::Matrix<double, Eigen::Dynamic, 21, Eigen::RowMajor>;
  using Rows6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
  Rows21 k_hat;    // exact element stiffness about o with h = 1 (N x 21)
  Rows21 k_check;  // one spring at the circumcentre, h = 1, area-weighted (zero-mode check)
  Rows6 b_normal;  // [n, (c - o) x n] per triangle: delta_n = b . V
  std::vector<Eigen::Vector3d> centroid_offset, normal, check_offset;  // about o, unmoved
  std::vector<double> area_mm2;
  // What moved_thickness and still_faces_head need of the unmoved triangle, precomputed.
  std::vector<double> thickness_mm, radial0_mm, facing0;
  std::vector<std::uint8_t> moves;
  double kn_h = 0, ks_h = 0;  // stiffness per area times thickness, MPa
  Eigen::Vector3d center{0, 0, 0};  // o
};

SweepTables build_sweep_tables(const JointModel& model, const Fragment& fragment,
                               const MechanicsParams& params);

// Solves the poses [first, first + count) of the grid (anterior-major) with the batched
// formulation; outcomes (and, when fields is non-null, count x N pressures) are filled in.
void solve_poses_batched(const JointModel& model, const SweepTables& tables,
                         const MechanicsParams& params, const JointSurfaceConfig& config,
                         const std::vector<Pose>& poses, std::vector<PoseOutcome>& outcomes,
                         float* fields);

}  // namespace coxa
