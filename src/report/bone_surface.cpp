#include "report/bone_surface.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace coxa::report {

int block_for(const LabelVolume& labels, int target_cells) {
  const auto& d = labels.geometry.dims;
  const std::int64_t longest = std::max({d[0], d[1], d[2]});
  return static_cast<int>(std::max<std::int64_t>(1, (longest + target_cells - 1) / target_cells));
}

TriangleMesh label_surface(const LabelVolume& labels, std::uint8_t label, int block,
                           const Eigen::Matrix4d& patient_to_hip, int smoothing_passes) {
  const VolumeGeometry& g = labels.geometry;
  const std::int64_t b = std::max(1, block);
  const std::int64_t cx = (g.dims[0] + b - 1) / b, cy = (g.dims[1] + b - 1) / b, cz = (g.dims[2] + b - 1) / b;
  std::vector<std::int32_t> count(static_cast<std::size_t>(cx * cy * cz), 0);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        if (labels.at(i, j, k) == label) ++count[static_cast<std::size_t>(i / b + cx * (j / b + cy * (k / b)))];
  const std::int64_t need = std::max<std::int64_t>(1, b * b * b / 4);
  auto inside = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    if (i < 0 || j < 0 || k < 0 || i >= cx || j >= cy || k >= cz) return false;
    return count[static_cast<std::size_t>(i + cx * (j + cy * k))] >= need;
  };

  TriangleMesh mesh;
  std::unordered_map<std::int64_t, std::int32_t> corner_index;
  auto corner = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    const std::int64_t key = i + (cx + 1) * (j + (cy + 1) * k);
    auto [it, added] = corner_index.try_emplace(key, static_cast<std::int32_t>(mesh.vertices.size()));
    if (added) mesh.vertices.emplace_back(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
    return it->second;
  };
  // For each inside cell and each of its 6 neighbours outside: one quad, wound so its normal
  // points out of the cell.
  static constexpr int dir[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (std::int64_t k = 0; k < cz; ++k)
    for (std::int64_t j = 0; j < cy; ++j)
      for (std::int64_t i = 0; i < cx; ++i) {
        if (!inside(i, j, k)) continue;
        for (const auto& d : dir) {
          if (inside(i + d[0], j + d[1], k + d[2])) continue;
          const int axis = d[0] ? 0 : d[1] ? 1 : 2;
          const int sign = d[0] + d[1] + d[2];
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          std::array<std::int64_t, 3> base{i, j, k};
          if (sign > 0) base[static_cast<std::size_t>(axis)] += 1;
          auto at = [&](int du, int dv) {
            std::array<std::int64_t, 3> c = base;
            c[static_cast<std::size_t>(u)] += du;
            c[static_cast<std::size_t>(v)] += dv;
            return corner(c[0], c[1], c[2]);
          };
          const std::int32_t q0 = at(0, 0), q1 = at(1, 0), q2 = at(1, 1), q3 = at(0, 1);
          // (u, v, axis) is right-handed: q0 q1 q2 is counter-clockwise seen from +axis.
          if (sign > 0) {
            mesh.triangles.push_back({q0, q1, q2});
            mesh.triangles.push_back({q0, q2, q3});
          } else {
            mesh.triangles.push_back({q0, q2, q1});
            mesh.triangles.push_back({q0, q3, q2});
          }
        }
      }

  // Laplacian smoothing over the edge neighbours (removes the staircase of the blocks).
  std::vector<std::vector<std::int32_t>> nbr(mesh.vertices.size());
  for (const auto& t : mesh.triangles)
    for (int a = 0; a < 3; ++a) nbr[static_cast<std::size_t>(t[a])].push_back(t[(a + 1) % 3]);
  for (int pass = 0; pass < smoothing_passes; ++pass) {
    const double lambda = pass % 2 == 0 ? 0.6 : -0.63;  // Taubin: smooth without shrinking
    std::vector<Eigen::Vector3d> next = mesh.vertices;
    for (std::size_t vi = 0; vi < nbr.size(); ++vi) {
      if (nbr[vi].empty()) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::int32_t w : nbr[vi]) mean += mesh.vertices[static_cast<std::size_t>(w)];
      mean /= static_cast<double>(nbr[vi].size());
      next[vi] = mesh.vertices[vi] + lambda * (mean - mesh.vertices[vi]);
    }
    mesh.vertices.swap(next);
  }
  // Block-corner coordinates -> voxel index (corner of block c is voxel c*b - 0.5) -> hip frame.
  for (Eigen::Vector3d& p : mesh.vertices) {
    const Eigen::Vector3d ijk = p * static_cast<double>(b) - Eigen::Vector3d::Constant(0.5);
    const Eigen::Vector3d lps = g.to_lps(ijk);
    p = (patient_to_hip * lps.homogeneous()).head<3>();
  }
  // A mirrored frame (left hip, det -1) flips the winding: keep triangles facing outward.
  if (patient_to_hip.topLeftCorner<3, 3>().determinant() * g.direction.determinant() < 0)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  return mesh;
}

TriangleMesh pelvis_surface_part(const coxa::TriangleMesh& pelvis, const std::vector<std::uint8_t>& moves,
                                 bool on_fragment, const std::string& name) {
  TriangleMesh out;
  out.name = name;
  std::vector<std::int32_t> map(pelvis.vertices_mm.size(), -1);
  for (std::size_t t = 0; t < pelvis.triangle_count(); ++t) {
    const bool moving = t < moves.size() && moves[t];
    if (moving != on_fragment) continue;
    std::array<std::int32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      auto& slot = map[static_cast<std::size_t>(pelvis.triangles[t][k])];
      if (slot < 0) {
        slot = static_cast<std::int32_t>(out.vertices.size());
        out.vertices.push_back(pelvis.vertices_mm[static_cast<std::size_t>(pelvis.triangles[t][k])]);
      }
      tri[static_cast<std::size_t>(k)] = slot;
    }
    out.triangles.push_back(tri);
  }
  return out;
}

TriangleMesh two_sided(const TriangleMesh& m) {
  TriangleMesh out = m;
  for (auto t : m.triangles) {
    std::swap(t[1], t[2]);
    out.triangles.push_back(t);
  }
  return out;
}

TriangleMesh head_sphere(double radius_mm) {
  TriangleMesh head;
  head.name = "femoral_head";
  const int nu = 32, nv = 16;
  for (int i = 0; i <= nv; ++i)
    for (int j = 0; j < nu; ++j) {
      const double th = M_PI * i / nv, ph = 2 * M_PI * j / nu;
      head.vertices.emplace_back(radius_mm * std::sin(th) * std::cos(ph),
                                 radius_mm * std::sin(th) * std::sin(ph), radius_mm * std::cos(th));
    }
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nu; ++j) {
      const int a = i * nu + j, b = i * nu + (j + 1) % nu, c = a + nu, e = b + nu;
      head.triangles.push_back({a, c, b});
      head.triangles.push_back({b, c, e});
    }
  return head;
}

}  // namespace coxa::report
