// Detects contacts that cannot resist some motion (physics.md section 3 and docs/physics.md).
//
// Normal-only springs on a spherical surface all point through the sphere's centre, so with
// rotations free the pelvis can turn about that centre at no cost: K is singular in exact
// arithmetic, and any solve returns an arbitrary rotation. On a triangulated sphere the flat
// facets leave a small spurious stiffness that shrinks with refinement, so the exact element
// K cannot tell a meshed sphere from a slightly aspherical joint. The check therefore uses
// one spring per triangle at its circumcentre (exactly through the centre on a meshed sphere)
// and compares, scale-free:
//   translation: lambda_min(Ktt) / lambda_max(Ktt)
//   rotation:    lambda_min(S) / (lambda_max(Ktt) L^2), S = Krr - Krt Ktt^-1 Ktr the rotational
//                stiffness about the elastic centre, L^2 the area-weighted mean squared
//                distance of the active triangles from their centroid.
// Both are independent of the reference point G.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "mechanics/element_table.hpp"

namespace coxa::mechanics {

// Returns the smaller of the ratios above over the active springs (translation only when
// dofs == translation). Returns 0 when no spring is active.
double stiffness_ratio(const JointModel& model, const ElementTable& table,
                       const std::vector<std::uint8_t>& active, PelvisDofs dofs);

// The same ratio from an assembled check matrix (6x6, row-major) and the active springs' area
// moments: total area, first moment sum(A r) and second moment sum(A |r|^2). Shared by the
// direct solve and the batched sweep.
double stiffness_ratio_from(const double* k_full, double area, const Eigen::Vector3d& first,
                            double second, PelvisDofs dofs);

}  // namespace coxa::mechanics
