// Per-triangle quantities of one solve, computed once before the active-set loop: the exact
// element stiffness (packed 6x6), the spring constants, and the centroid offset from G.
#pragma once
#include <Eigen/Core>
#include <array>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "coxa/detail/packed_sym6.hpp"

namespace coxa::mechanics {

struct ElementTable {
  std::vector<std::array<double, detail::packed6_size>> stiffness;  // K_e about G, N/mm etc.
  std::vector<double> kn;               // normal stiffness per area, N/mm^3
  std::vector<double> ks;               // shear stiffness per area, N/mm^3 (0 for "normal")
  std::vector<Eigen::Vector3d> centroid_offset;  // centroid - G, mm
  std::vector<Eigen::Vector3d> check_offset;     // circumcentre (or centroid) - G, for the
                                                 // zero-stiffness check (see stiffness_check)
};

ElementTable build_element_table(const JointModel& model, const MechanicsParams& params);
// The same about another reference point than model.pelvis_reference_mm (the sweep's tables
// are about the rotation centre), so no copy of the model is needed to carry it.
ElementTable build_element_table(const JointModel& model, const MechanicsParams& params,
                                 const Eigen::Vector3d& reference_mm);

}  // namespace coxa::mechanics
