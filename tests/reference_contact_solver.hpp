// The test oracle of solve_contact (reference_contact_solver.cpp says what it is): the direct
// Eigen active-set solve, its per-triangle element table and its zero-stiffness check.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "pose/packed_sym6.hpp"

namespace coxa::reference {

// Per-triangle quantities of one solve, computed once before the active-set loop: the exact
// element stiffness (packed 6x6), the spring constants, and the centroid offset from G.
struct ElementTable {
  std::vector<std::array<double, detail::packed6_size>> stiffness;  // K_e about G, N/mm etc.
  std::vector<double> kn;               // normal stiffness per area, N/mm^3
  std::vector<double> ks;               // shear stiffness per area, N/mm^3 (0 for "normal")
  std::vector<Eigen::Vector3d> centroid_offset;  // centroid - G, mm
  std::vector<Eigen::Vector3d> check_offset;     // circumcentre (or centroid) - G, for the
                                                 // zero-stiffness check
  std::vector<double> gap;  // initial separation g per triangle, mm: the model's initial_gap_mm
                            // with contact.initial_gap = "articular", else 0
};

ElementTable build_element_table(const JointModel& model, const MechanicsParams& params);

// The zero-stiffness ratio (src/pose/zero_mode_check.hpp) of the active springs,
// assembled from the table (translation only when dofs == translation); 0 when none is active.
double stiffness_ratio(const JointModel& model, const ElementTable& table,
                       const std::vector<std::uint8_t>& active, PelvisDofs dofs);

// The same ratio from an assembled check matrix (6x6, row-major) and the active springs' area
// moments: total area, first moment sum(A r) and second moment sum(A |r|^2).
double stiffness_ratio_from(const double* k_full, double area, const Eigen::Vector3d& first,
                            double second, PelvisDofs dofs);

// The solve as solve_contact did it before the shared per-pose code: same statuses, active set
// and iterations, pressures equal to round-off (the equivalence test checks it).
ContactResult solve_contact(const JointModel& model, const MechanicsParams& params);

}  // namespace coxa::reference
