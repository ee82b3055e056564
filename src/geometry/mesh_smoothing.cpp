// Taubin's lambda|mu smoothing (mesh_smoothing.hpp).
#include "coxa/mesh_smoothing.hpp"

#include <algorithm>
#include <vector>

namespace coxa {

void taubin_smooth(TriangleMesh& mesh, int passes) {
  const std::size_t n = mesh.vertex_count();
  std::vector<std::vector<std::int32_t>> neighbours(n);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      neighbours[static_cast<std::size_t>(t[k])].push_back(t[(k + 1) % 3]);
      neighbours[static_cast<std::size_t>(t[k])].push_back(t[(k + 2) % 3]);
    }
  for (auto& v : neighbours) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  std::vector<Eigen::Vector3d> next(n);
  const auto step = [&](double factor) {
    for (std::size_t i = 0; i < n; ++i) {
      if (neighbours[i].empty()) {
        next[i] = mesh.vertices_mm[i];
        continue;
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::int32_t j : neighbours[i]) mean += mesh.vertices_mm[static_cast<std::size_t>(j)];
      mean /= static_cast<double>(neighbours[i].size());
      next[i] = mesh.vertices_mm[i] + factor * (mean - mesh.vertices_mm[i]);
    }
    mesh.vertices_mm.swap(next);
  };
  for (int p = 0; p < passes; ++p) {
    step(0.5);
    step(-0.53);
  }
}

}  // namespace coxa
