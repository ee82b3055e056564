// Geometry helpers: sphere fits, analytic spherical caps, rays against meshes and spheres.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products throughout the mechanics
#include <optional>
#include <vector>

#include "coxa/mesh.hpp"

namespace coxa {

struct SphereFit {
  Eigen::Vector3d center_mm{0, 0, 0};
  double radius_mm = 0;
  double rms_residual_mm = 0;  // RMS of |p - c| - r over the points used
  std::size_t points_used = 0;
};

// Least-squares sphere through the points: the algebraic (linear) fit refined by Gauss-Newton
// on the geometric distance. Throws InputError for fewer than 4 points or coplanar points.
SphereFit fit_sphere(const std::vector<Eigen::Vector3d>& points);

// A spherical cap of the given radius and half-angle about `axis` (unit; the pole direction
// from the centre), triangulated in `rings` concentric rings (6 * rings^2 triangles), every
// vertex on the sphere. half_angle_deg = 90 is a hemisphere; it must be below 180.
TriangleMesh make_spherical_cap(const Eigen::Vector3d& center_mm, double radius_mm,
                                const Eigen::Vector3d& axis, double half_angle_deg, int rings);

// Smallest t > min_t with o + t d on the sphere (d unit), if any.
std::optional<double> ray_sphere(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                 const Eigen::Vector3d& center, double radius, double min_t = 0);

// Moller-Trumbore ray/triangle intersection: t > min_t of the hit, if any.
std::optional<double> ray_triangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                   const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& c, double min_t = 0);

// Triangles of a mesh binned by their direction as seen from a centre point, so rays that
// start near the centre (or pass near it radially) test only a few triangles.
class DirectionalIndex {
 public:
  DirectionalIndex(const TriangleMesh& mesh, const Eigen::Vector3d& center_mm, double bin_deg = 2.0);
  // Nearest hit of the ray o + t d (t > min_t) with the mesh, testing the triangles binned
  // near the direction of `probe` - centre (and neighbouring bins); falls back to every
  // triangle when `exhaustive`. `triangle` (optional) receives the index of the triangle hit.
  std::optional<double> first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                  const Eigen::Vector3d& probe, double min_t = 0,
                                  bool exhaustive = false, std::int32_t* triangle = nullptr) const;

 private:
  int bin_of(const Eigen::Vector3d& direction) const;
  const TriangleMesh& mesh_;
  Eigen::Vector3d center_;
  int n_theta_, n_phi_;
  std::vector<std::vector<std::int32_t>> bins_;
};

}  // namespace coxa
