// The plane tangent to the pelvis's anterior side at both ASIS and the pubic bodies: the
// supporting plane of the bone in the four regions, found by iteration. With the normal n, the
// contact in each region is its bone point farthest along n; the plane through the two ASIS
// contacts and the pubic contacts' midpoint gives the next n. The contacts jump between the
// vertices of the bone's convex hull and the iteration ends where none moves (a few steps from
// the scanner's anterior axis on a supine pelvis).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "segmentation/pelvic_landmarks_detail.hpp"

namespace coxa::seg {

namespace {

constexpr int max_iterations = 50;
constexpr double settled_rad = 1e-5;  // 0.0006 deg
constexpr std::size_t edge_candidates = 24;  // voxels per region whose edge is refined
constexpr double edge_search_mm = 4.0, edge_step_mm = 0.05;

// Where the bone's edge lies beyond voxel centre p along n: the last point at or above the
// threshold before the HU falls below it, by trilinear sampling (partial volume puts the
// half-height edge between voxel centres).
Eigen::Vector3d edge_along(const HuVolume& ct, double threshold_hu, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& n) {
  double previous = trilinear_hu(ct, p);
  if (previous < threshold_hu) return p;
  for (double t = edge_step_mm; t <= edge_search_mm; t += edge_step_mm) {
    const double hu = trilinear_hu(ct, p + t * n);
    if (hu < threshold_hu) {
      const double back = (previous - threshold_hu) / (previous - hu) * edge_step_mm;
      return p + (t - edge_step_mm + back) * n;
    }
    previous = hu;
  }
  return p + edge_search_mm * n;
}

// The region's contact for normal n: among its voxels farthest along n, the edge farthest.
Eigen::Vector3d contact(const HuVolume& ct, double threshold_hu,
                        const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& n) {
  std::vector<std::pair<double, std::size_t>> height(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) height[i] = {n.dot(points[i]), i};
  const std::size_t k = std::min(edge_candidates, height.size());
  std::partial_sort(height.begin(), height.begin() + static_cast<std::ptrdiff_t>(k), height.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });
  Eigen::Vector3d best = points[height[0].second];
  double best_height = -std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < k; ++c) {
    const Eigen::Vector3d e = edge_along(ct, threshold_hu, points[height[c].second], n);
    if (n.dot(e) > best_height) {
      best_height = n.dot(e);
      best = e;
    }
  }
  return best;
}

Eigen::Vector3d plane_normal(const std::array<Eigen::Vector3d, 4>& c, const Eigen::Vector3d& toward) {
  const Eigen::Vector3d pubic = 0.5 * (c[pubic_right] + c[pubic_left]);
  Eigen::Vector3d n = (pubic - c[asis_right]).cross(c[asis_left] - c[asis_right]);
  if (!(n.norm() > 0)) return toward;
  n.normalize();
  return n.dot(toward) >= 0 ? n : Eigen::Vector3d(-n);
}

}  // namespace

TangentPlane anterior_tangent_plane(const HuVolume& ct, double threshold_hu,
                                    const RegionPoints& regions,
                                    const Eigen::Vector3d& start_normal) {
  TangentPlane plane;
  Eigen::Vector3d n = start_normal.normalized();
  for (const auto& r : regions)
    if (r.empty()) return plane;
  for (int it = 1; it <= max_iterations; ++it) {
    for (int r = 0; r < 4; ++r)
      plane.contact_mm[static_cast<std::size_t>(r)] =
          contact(ct, threshold_hu, regions[static_cast<std::size_t>(r)], n);
    const Eigen::Vector3d next = plane_normal(plane.contact_mm, start_normal);
    plane.iterations = it;
    const double turn = std::acos(std::clamp(next.dot(n), -1.0, 1.0));
    n = next;
    if (turn < settled_rad) {
      plane.converged = true;
      break;
    }
  }
  plane.normal = n;
  return plane;
}

}  // namespace coxa::seg
