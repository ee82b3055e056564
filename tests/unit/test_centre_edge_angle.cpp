// The centre-edge scan (src/geometry/centre_edge_angle.hpp) on coverage known by construction:
// covered from the medial side up to an edge angle, with or without label holes.
#include <gtest/gtest.h>

#include <cmath>

#include "coxa/units.hpp"
#include "geometry/centre_edge_angle.hpp"

namespace coxa {
namespace {

// Covered (>= 0) where the direction's angle from vertical toward +x is at most edge_deg,
// except in the holes [hole_from, hole_to).
struct Coverage {
  double edge_deg;
  double hole_from = 1e9, hole_to = 1e9;
  double operator()(const Eigen::Vector3d& d) const {
    const double a = rad_to_deg(std::atan2(d.x(), d.z()));
    if (a >= hole_from && a < hole_to) return -1;
    return a <= edge_deg + 1e-9 ? 1.0 : -1.0;
  }
};

TEST(CentreEdgeAngle, TheEdgeWhereverItLies) {
  for (double edge : {-30.0, -6.0, -4.0, -1.0, -0.25, 0.0, 12.0, 35.5}) {
    const double got = detail::centre_edge_angle(Coverage{edge}, Eigen::Vector3d::UnitX());
    // Negative edges are found stepping medially from vertical: the first covered step.
    EXPECT_NEAR(got, edge, detail::centre_edge_step_deg + 1e-9) << edge;
  }
}

TEST(CentreEdgeAngle, HolesNarrowerThanTheLimitAreBridgedWiderOnesEndTheScan) {
  const Eigen::Vector3d lateral = Eigen::Vector3d::UnitX();
  EXPECT_NEAR(detail::centre_edge_angle(Coverage{30.0, 10.0, 13.0}, lateral), 30.0, 0.26);
  EXPECT_NEAR(detail::centre_edge_angle(Coverage{30.0, 10.0, 20.0}, lateral), 9.75, 0.26);
  // A hole at vertical itself is not bridged: the edge lies medially of it.
  EXPECT_LT(detail::centre_edge_angle(Coverage{30.0, -1.0, 2.0}, lateral), 0.0);
}

}  // namespace
}  // namespace coxa
