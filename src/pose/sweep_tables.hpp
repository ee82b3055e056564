// The triangle tables of the sweep (docs/sweep-math.md): what the shared per-pose code reads.
// Element matrices are computed once per model about the rotation centre o with unit
// thickness and carried to every pose by K(pose) = T [sum_e w_e Khat_e] T^T (moving
// triangles) + sum_e w_e Khat_e (fixed ones), w_e = active_e / h_e(pose). Rows are stored
// moving-first so both groups are contiguous; model_index maps rows back to triangles.
// The per-pose code is src/pose/pose_solve.hpp, shared with the CUDA backend.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "coxa/config.hpp"
#include "coxa/contact_solver.hpp"
#include "pose/pose_solve.hpp"
#include "coxa/osteotomy.hpp"
#include "coxa/sweep.hpp"

namespace coxa {

struct SweepTables {
  int n = 0, n_moving = 0;
  std::vector<double> k_table;  // n x 42 row-major: [Khat (21) | Kcheck (21)] per row
  std::vector<double> b_normal;  // n x 6
  std::vector<double> ox, oy, oz, nx, ny, nz, cx, cy, cz;
  std::vector<double> area_mm2, thickness_mm, radial0_mm, facing0;
  std::vector<double> cartilage_mm;  // h0 - g0 per row: contact.initial_gap = "articular" only
  std::vector<double> max_length_mm;  // max_gap_mm + h0 - g0 per row: models with a gap only
  std::vector<std::uint64_t> set_key;
  std::vector<std::int32_t> model_index;
  detail::PoseTablesView scalars;  // the scalar parameters (pointers unset)
  double ks_h = 0;  // shear stiffness per area times h, MPa (0 for normal springs): the
                    // single analysis's shear stresses (the sweep reports none)

  // The tables with pointers into this object's vectors (host memory).
  detail::PoseTablesView view() const;
};

SweepTables build_sweep_tables(const JointModel& model, const Fragment& fragment,
                               const MechanicsParams& params, const JointSurfaceConfig& config);

// Rotation (row-major) and translation of a pose, as posed_model applies them.
void pose_transform(const Pose& pose, double* r9, double* t3);

// A pose's totals as they are (the sweep driver gives a failed pose its NaN).
PoseOutcome outcome_from_totals(const detail::PoseTotals& totals);

}  // namespace coxa
