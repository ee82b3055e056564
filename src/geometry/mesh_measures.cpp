#include "coxa/mesh_measures.hpp"

#include <Eigen/Geometry>
#include <map>
#include <utility>

namespace coxa {

double mesh_area_mm2(const TriangleMesh& mesh) {
  double area = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices_mm[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d& b = mesh.vertices_mm[static_cast<std::size_t>(t[1])];
    const Eigen::Vector3d& c = mesh.vertices_mm[static_cast<std::size_t>(t[2])];
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

double mesh_enclosed_volume_mm3(const TriangleMesh& mesh) {
  // Relative to the first vertex, so that a surface far from the origin loses no digits.
  if (mesh.vertices_mm.empty()) return 0;
  const Eigen::Vector3d o = mesh.vertices_mm.front();
  double six_v = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices_mm[static_cast<std::size_t>(t[0])] - o;
    const Eigen::Vector3d b = mesh.vertices_mm[static_cast<std::size_t>(t[1])] - o;
    const Eigen::Vector3d c = mesh.vertices_mm[static_cast<std::size_t>(t[2])] - o;
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

std::size_t mesh_bad_edge_count(const TriangleMesh& mesh) {
  // Per undirected edge: how often it is traversed low->high and high->low.
  std::map<std::pair<std::int32_t, std::int32_t>, std::pair<int, int>> uses;
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      const std::int32_t a = t[static_cast<std::size_t>(e)], b = t[static_cast<std::size_t>((e + 1) % 3)];
      auto& u = uses[{std::min(a, b), std::max(a, b)}];
      (a < b ? u.first : u.second) += 1;
    }
  std::size_t bad = 0;
  for (const auto& [edge, u] : uses)
    if (u.first != 1 || u.second != 1) ++bad;
  return bad;
}

}  // namespace coxa
