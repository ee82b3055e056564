// The centre-edge scan shared by the pre-operative coverage (coverage.cpp) and the per-pose
// coverage of a sweep (pose_coverage.cpp), so both measure the angle the same way.
#pragma once
#include <Eigen/Core>
#include <cmath>

#include "coxa/units.hpp"

namespace coxa::detail {

inline constexpr double centre_edge_step_deg = 0.25;

// In the plane spanned by superior (z) and `toward`, the last angle from vertical toward
// `toward` up to which the head stays covered (covered(direction) >= 0); negative when the edge
// lies on the other side of vertical. A template so the covered test inlines in hot loops.
template <typename Covered>
double centre_edge_angle(const Covered& covered, const Eigen::Vector3d& toward) {
  auto dir = [&](double deg) {
    const double a = deg_to_rad(deg);
    return Eigen::Vector3d(std::sin(a) * toward + std::cos(a) * Eigen::Vector3d::UnitZ());
  };
  constexpr double step = centre_edge_step_deg;
  if (covered(dir(0.0)) >= 0) {
    double last = 0.0;
    for (double a = step; a <= 120.0; a += step) {
      if (covered(dir(a)) < 0) break;
      last = a;
    }
    return last;
  }
  for (double a = -step; a >= -90.0; a -= step)
    if (covered(dir(a)) >= 0) return a;
  return -90.0;
}

}  // namespace coxa::detail
