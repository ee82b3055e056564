// Analytic spherical caps triangulated in concentric rings: ring i (i = 1..N) at polar angle
// i * alpha / N carries 6 i vertices, so triangles stay near-equilateral and every vertex lies
// exactly on the sphere (6 N^2 triangles). Used by the demo and by closed-form tests.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/units.hpp"

namespace coxa {

TriangleMesh make_spherical_cap(const Eigen::Vector3d& center_mm, double radius_mm,
                                const Eigen::Vector3d& axis, double half_angle_deg, int rings) {
  if (!(radius_mm > 0) || !(half_angle_deg > 0 && half_angle_deg < 180) || rings < 1)
    throw ConfigError(fmt::format("spherical cap: radius {} mm, half-angle {} deg, {} rings; "
                                  "expected radius > 0, 0 < half-angle < 180, rings >= 1",
                                  radius_mm, half_angle_deg, rings));
  const Eigen::Vector3d z = axis.normalized();
  // Any unit vector perpendicular to the axis starts the azimuth.
  Eigen::Vector3d x = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  x = (x - x.dot(z) * z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  const double alpha = deg_to_rad(half_angle_deg);
  TriangleMesh mesh;
  mesh.vertices_mm.push_back(center_mm + radius_mm * z);
  std::vector<std::int32_t> ring_start{0};
  for (int i = 1; i <= rings; ++i) {
    ring_start.push_back(static_cast<std::int32_t>(mesh.vertices_mm.size()));
    const double theta = alpha * i / rings;
    const int count = 6 * i;
    for (int k = 0; k < count; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / count;
      const Eigen::Vector3d d = std::sin(theta) * (std::cos(phi) * x + std::sin(phi) * y) +
                                std::cos(theta) * z;
      mesh.vertices_mm.push_back(center_mm + radius_mm * d);
    }
  }
  // Zip ring i-1 (count a) to ring i (count b) in order of azimuth.
  for (int i = 1; i <= rings; ++i) {
    const int a = i == 1 ? 1 : 6 * (i - 1);
    const int b = 6 * i;
    const std::int32_t sa = ring_start[static_cast<std::size_t>(i - 1)];
    const std::int32_t sb = ring_start[static_cast<std::size_t>(i)];
    if (i == 1) {  // a fan around the pole
      for (int k = 0; k < b; ++k) mesh.triangles.push_back({sa, sb + k, sb + (k + 1) % b});
      continue;
    }
    int ia = 0, ib = 0;
    while (ia < a || ib < b) {
      // Azimuth of the next vertex on each ring, as a fraction of a turn.
      const double next_a = static_cast<double>(ia + 1) / a;
      const double next_b = static_cast<double>(ib + 1) / b;
      const std::int32_t va = sa + (ia % a), vb = sb + (ib % b);
      if (ib < b && (next_b <= next_a || ia >= a)) {
        mesh.triangles.push_back({va, vb, sb + ((ib + 1) % b)});
        ++ib;
      } else {
        mesh.triangles.push_back({va, vb, sa + ((ia + 1) % a)});
        ++ia;
      }
    }
  }
  return mesh;
}

}  // namespace coxa
