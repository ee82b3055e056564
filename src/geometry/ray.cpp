// Rays against spheres and triangles, and a directional index that keeps ray casting from
// the femoral head centre cheap (a few triangles per ray instead of the whole mesh).
#include <cmath>
#include <numbers>

#include "coxa/geometry.hpp"

namespace coxa {

std::optional<double> ray_sphere(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                 const Eigen::Vector3d& center, double radius, double min_t) {
  const Eigen::Vector3d d = origin - center;
  const double b = d.dot(dir);
  const double disc = b * b - (d.squaredNorm() - radius * radius);
  if (disc < 0) return std::nullopt;
  const double s = std::sqrt(disc);
  if (-b - s > min_t) return -b - s;
  if (-b + s > min_t) return -b + s;
  return std::nullopt;
}

std::optional<double> ray_triangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                   const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& c, double min_t) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d p = dir.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-14 * e1.norm() * e2.norm()) return std::nullopt;  // parallel
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = origin - a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return std::nullopt;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = dir.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return std::nullopt;
  const double t = e2.dot(q) * inv;
  if (t > min_t) return t;
  return std::nullopt;
}

DirectionalIndex::DirectionalIndex(const TriangleMesh& mesh, const Eigen::Vector3d& center_mm,
                                   double bin_deg)
    : mesh_(mesh), center_(center_mm) {
  n_theta_ = std::max(1, static_cast<int>(std::ceil(180.0 / bin_deg)));
  n_phi_ = 2 * n_theta_;
  bins_.resize(static_cast<std::size_t>(n_theta_ * n_phi_));
  // A triangle goes into every bin of the (theta, phi) box spanned by its corners, widened
  // by one bin so rays through its interior near a bin edge still find it.
  const double dtheta = std::numbers::pi / n_theta_, dphi = 2 * std::numbers::pi / n_phi_;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    double th_lo = 1e9, th_hi = -1e9;
    double ph[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = (mesh.vertices_mm[static_cast<std::size_t>(mesh.triangles[t][k])] -
                                 center_).normalized();
      const double th = std::acos(std::clamp(d.z(), -1.0, 1.0));
      th_lo = std::min(th_lo, th);
      th_hi = std::max(th_hi, th);
      ph[k] = std::atan2(d.y(), d.x());
    }
    // Azimuth span, handling the wrap at +-pi: take the shortest arc containing all three.
    double lo = std::min({ph[0], ph[1], ph[2]}), hi = std::max({ph[0], ph[1], ph[2]});
    if (hi - lo > std::numbers::pi) {
      for (double& v : ph)
        if (v < 0) v += 2 * std::numbers::pi;
      lo = std::min({ph[0], ph[1], ph[2]});
      hi = std::max({ph[0], ph[1], ph[2]});
    }
    // Great-circle edges bulge beyond the corners' angular box: widen it by the triangle's
    // angular radius (largest angle between a corner and the centroid direction), and treat
    // a triangle that contains a pole (or reaches the pole's bins) as covering every azimuth.
    const auto& tri = mesh.triangles[t];
    Eigen::Vector3d d3[3];
    for (int k = 0; k < 3; ++k)
      d3[k] = (mesh.vertices_mm[static_cast<std::size_t>(tri[k])] - center_).normalized();
    const Eigen::Vector3d mid = (d3[0] + d3[1] + d3[2]).normalized();
    double spread = 0.0;
    for (const auto& d : d3) spread = std::max(spread, std::acos(std::clamp(d.dot(mid), -1.0, 1.0)));
    const int widen = 1 + static_cast<int>(std::ceil(spread / dtheta));
    auto contains = [&](const Eigen::Vector3d& pole) {
      const double s0 = d3[0].cross(d3[1]).dot(pole), s1 = d3[1].cross(d3[2]).dot(pole),
                   s2 = d3[2].cross(d3[0]).dot(pole);
      return (s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0);
    };
    const int it0 = std::max(0, static_cast<int>(std::floor(th_lo / dtheta)) - widen);
    const int it1 = std::min(n_theta_ - 1, static_cast<int>(std::floor(th_hi / dtheta)) + widen);
    const bool near_pole = it0 == 0 || it1 == n_theta_ - 1 || contains(Eigen::Vector3d::UnitZ()) ||
                           contains(-Eigen::Vector3d::UnitZ());
    int ip0 = static_cast<int>(std::floor((lo + std::numbers::pi) / dphi)) - widen;
    int ip1 = static_cast<int>(std::floor((hi + std::numbers::pi) / dphi)) + widen;
    if (near_pole) {
      ip0 = 0;
      ip1 = n_phi_ - 1;
    }
    for (int i = it0; i <= it1; ++i)
      for (int j = ip0; j <= ip1; ++j) {
        const int jj = ((j % n_phi_) + n_phi_) % n_phi_;
        bins_[static_cast<std::size_t>(i * n_phi_ + jj)].push_back(static_cast<std::int32_t>(t));
      }
  }
}

int DirectionalIndex::bin_of(const Eigen::Vector3d& direction) const {
  const Eigen::Vector3d d = direction.normalized();
  const double th = std::acos(std::clamp(d.z(), -1.0, 1.0));
  const double ph = std::atan2(d.y(), d.x()) + std::numbers::pi;
  const int i = std::min(n_theta_ - 1, static_cast<int>(th / (std::numbers::pi / n_theta_)));
  const int j = std::min(n_phi_ - 1, static_cast<int>(ph / (2 * std::numbers::pi / n_phi_)));
  return i * n_phi_ + j;
}

std::optional<double> DirectionalIndex::first_hit(const Eigen::Vector3d& origin,
                                                  const Eigen::Vector3d& dir,
                                                  const Eigen::Vector3d& probe, double min_t,
                                                  bool exhaustive, std::int32_t* triangle) const {
  std::optional<double> best;
  auto test = [&](std::int32_t t) {
    const auto& tri = mesh_.triangles[static_cast<std::size_t>(t)];
    const auto hit = ray_triangle(origin, dir, mesh_.vertices_mm[static_cast<std::size_t>(tri[0])],
                                  mesh_.vertices_mm[static_cast<std::size_t>(tri[1])],
                                  mesh_.vertices_mm[static_cast<std::size_t>(tri[2])], min_t);
    if (hit && (!best || *hit < *best)) {
      best = hit;
      if (triangle) *triangle = t;
    }
  };
  if (exhaustive) {
    for (std::size_t t = 0; t < mesh_.triangles.size(); ++t) test(static_cast<std::int32_t>(t));
    return best;
  }
  for (std::int32_t t : bins_[static_cast<std::size_t>(bin_of(probe - center_))]) test(t);
  return best;
}

}  // namespace coxa
