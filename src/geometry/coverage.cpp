// Coverage angles from the acetabular depth around the head (definitions in coverage.hpp).
#include "coxa/coverage.hpp"

#include "geometry/centre_edge_angle.hpp"

#include <cmath>
#include <numbers>

#include "coxa/units.hpp"

namespace coxa {

namespace {
constexpr double kStepDeg = detail::centre_edge_step_deg;
using detail::centre_edge_angle;
}  // namespace

Coverage measure_coverage(const AcetabularDepth& depth, double head_radius_mm,
                          double max_gap_mm) {
  auto covered = [&](const Eigen::Vector3d& d) {
    const double r = depth(d);
    return covers_head(r, head_radius_mm, max_gap_mm) ? r : -1.0;
  };
  Coverage c;
  const Eigen::Vector3d lateral = Eigen::Vector3d::UnitX(), anterior = Eigen::Vector3d::UnitY();
  c.lce_deg = centre_edge_angle(covered, lateral);
  c.ace_deg = centre_edge_angle(covered, anterior);
  // Tonnis: from the sourcil's medial end (45 deg medial, or the nearest covered direction
  // toward vertical) to the lateral edge.
  auto coronal = [&](double deg) {
    const double a = deg_to_rad(deg);
    return Eigen::Vector3d(std::sin(a), 0.0, std::cos(a));
  };
  double medial_deg = -45.0;
  while (medial_deg < c.lce_deg && covered(coronal(medial_deg)) < 0) medial_deg += kStepDeg;
  const double rm = covered(coronal(medial_deg)), rl = covered(coronal(c.lce_deg));
  if (rm > 0 && rl > 0) {
    const Eigen::Vector3d pm = rm * coronal(medial_deg), pl = rl * coronal(c.lce_deg);
    c.acetabular_index_deg = rad_to_deg(std::atan2(pl.z() - pm.z(), pl.x() - pm.x()));
  } else {
    c.acetabular_index_deg = std::nan("");
  }
  // Superior hemisphere share, area-weighted (sin theta) on a 1 x 2 degree grid.
  double total = 0, hit = 0;
  for (double th = 0.5; th < 90.0; th += 1.0) {
    const double w = std::sin(deg_to_rad(th));
    for (double ph = 1.0; ph < 360.0; ph += 2.0) {
      const double t = deg_to_rad(th), p = deg_to_rad(ph);
      const Eigen::Vector3d d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
      total += w;
      if (covered(d) >= 0) hit += w;
    }
  }
  c.head_coverage_pct = 100.0 * hit / total;
  return c;
}

}  // namespace coxa
