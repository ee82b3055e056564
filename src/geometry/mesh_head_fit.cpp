// The femoral head sphere of a mesh (mesh_prepare_detail.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "coxa/error.hpp"
#include "geometry/mesh_prepare_detail.hpp"

namespace coxa::detail {

SphereFit fit_cartilage_head(const TriangleMesh& head) {
  const SphereFit first = fit_sphere(head.vertices_mm);
  constexpr int bins_theta = 36, bins_phi = 72;
  std::vector<int> best(bins_theta * bins_phi, -1);
  std::vector<double> best_r(best.size(), -1.0);
  for (std::size_t i = 0; i < head.vertices_mm.size(); ++i) {
    const Eigen::Vector3d d = head.vertices_mm[i] - first.center_mm;
    const double r = d.norm();
    if (!(r > 0)) continue;
    const double th = std::acos(std::clamp(d.z() / r, -1.0, 1.0));
    const double ph = std::atan2(d.y(), d.x()) + M_PI;
    const int b = std::min(bins_theta - 1, static_cast<int>(th / M_PI * bins_theta)) * bins_phi +
                  std::min(bins_phi - 1, static_cast<int>(ph / (2 * M_PI) * bins_phi));
    if (r > best_r[static_cast<std::size_t>(b)]) {
      best_r[static_cast<std::size_t>(b)] = r;
      best[static_cast<std::size_t>(b)] = static_cast<int>(i);
    }
  }
  std::vector<Eigen::Vector3d> outer;
  for (int i : best)
    if (i >= 0) outer.push_back(head.vertices_mm[static_cast<std::size_t>(i)]);
  return outer.size() >= 20 ? fit_sphere(outer) : first;
}

namespace {

// The acetabulum's vertices hashed on a grid of `cell` mm, for "is a femur vertex within cell
// of the acetabulum" without testing every pair.
class VertexGrid {
 public:
  VertexGrid(const std::vector<Eigen::Vector3d>& points, double cell) : points_(points), cell_(cell) {
    for (std::size_t i = 0; i < points.size(); ++i) cells_[key(points[i])].push_back(i);
  }
  bool any_within(const Eigen::Vector3d& p) const {
    const double r2 = cell_ * cell_;
    const Eigen::Vector3i c = index(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(pack(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (std::size_t i : it->second)
            if ((points_[i] - p).squaredNorm() <= r2) return true;
        }
    return false;
  }

 private:
  Eigen::Vector3i index(const Eigen::Vector3d& p) const {
    return (p / cell_).array().floor().cast<int>();
  }
  static std::int64_t pack(const Eigen::Vector3i& c) {
    return (static_cast<std::int64_t>(c.x()) & 0x1fffff) | ((static_cast<std::int64_t>(c.y()) & 0x1fffff) << 21) |
           ((static_cast<std::int64_t>(c.z()) & 0x1fffff) << 42);
  }
  std::int64_t key(const Eigen::Vector3d& p) const { return pack(index(p)); }
  const std::vector<Eigen::Vector3d>& points_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
};

}  // namespace

SphereFit fit_bone_head(const TriangleMesh& femur, const TriangleMesh& acetabulum, double near_mm) {
  const VertexGrid grid(acetabulum.vertices_mm, near_mm);
  std::vector<Eigen::Vector3d> seed;
  for (const auto& v : femur.vertices_mm)
    if (grid.any_within(v)) seed.push_back(v);
  if (seed.size() < 20)
    throw InputError(fmt::format(
        "femoral head mesh: only {} of its {} vertices lie within {} mm (joint_surface.max_gap_mm) "
        "of the acetabulum mesh; expected the femoral head's surface facing the socket (are both "
        "files of the same hip, in the same frame and in mm?)",
        seed.size(), femur.vertex_count(), near_mm));
  // The part facing the socket is a cap of the head: its fit seeds the sphere, and the refits
  // take the femur's vertices near that sphere on the socket's side of the head's equator -
  // the rest of the head, without the neck and the trochanters (which lie beyond it).
  SphereFit fit = fit_sphere(seed);
  Eigen::Vector3d toward_socket = Eigen::Vector3d::Zero();
  for (const auto& v : seed) toward_socket += v;
  toward_socket = (toward_socket / static_cast<double>(seed.size()) - fit.center_mm).normalized();
  // Each refit narrows the band to three times the last fit's rms (at most 8 % of the radius,
  // at least 0.5 mm), so the neck's flare and the fovea's pit drop out as the fit settles.
  for (int pass = 0; pass < 5; ++pass) {
    const double band = std::clamp(3.0 * fit.rms_residual_mm, 0.5, 0.08 * fit.radius_mm);
    std::vector<Eigen::Vector3d> near;
    for (const auto& v : femur.vertices_mm) {
      const Eigen::Vector3d d = v - fit.center_mm;
      if (std::abs(d.norm() - fit.radius_mm) < band && d.dot(toward_socket) > -0.2 * fit.radius_mm)
        near.push_back(v);
    }
    if (near.size() < 20) break;
    fit = fit_sphere(near);
  }
  return fit;
}

}  // namespace coxa::detail
