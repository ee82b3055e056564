// The acetabular fragment: joint-surface triangles inside the cut, and the pelvis voxels
// inside the cut that are connected to the acetabulum (a flood fill from the bone just behind
// the joint surface, staying inside the cut), relabelled label_fragment; for a model from
// meshes, the same fill over the pelvis surface's triangles and their shared edges.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <utility>

#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/osteotomy.hpp"

namespace coxa {

namespace {

// Marks f.pelvis_triangle_moves: a flood fill over triangles sharing an edge, both inside the
// cut, from the pelvis-surface triangles that the rays from the head centre through the
// fragment's joint-surface triangles hit first.
void cut_pelvis_surface(const JointModel& model, Fragment& f) {
  const TriangleMesh& m = model.pelvis_surface_mm;
  const JointSurface& s = model.surface;
  const std::size_t n = m.triangle_count();
  f.pelvis_triangle_moves.assign(n, 0);
  auto centroid = [&](std::size_t t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += m.vertices_mm[static_cast<std::size_t>(m.triangles[t][k])];
    return Eigen::Vector3d(c / 3.0);
  };
  std::vector<std::uint8_t> in_cut(n);
  for (std::size_t t = 0; t < n; ++t) in_cut[t] = f.cut.inside(centroid(t));

  // Edges as (lower vertex, higher vertex) keys, sorted, so the triangles on one edge are
  // neighbours in the list (welded meshes share vertex indices along an edge).
  std::vector<std::pair<std::uint64_t, std::int32_t>> edges;
  edges.reserve(3 * n);
  for (std::size_t t = 0; t < n; ++t) {
    if (!in_cut[t]) continue;  // only edges inside the cut carry the fill
    for (int k = 0; k < 3; ++k) {
      auto a = static_cast<std::uint32_t>(m.triangles[t][k]);
      auto b = static_cast<std::uint32_t>(m.triangles[t][(k + 1) % 3]);
      if (a > b) std::swap(a, b);
      edges.emplace_back((static_cast<std::uint64_t>(a) << 32) | b, static_cast<std::int32_t>(t));
    }
  }
  std::sort(edges.begin(), edges.end());
  // Per triangle, the positions of its three edges in `edges`.
  std::vector<std::array<std::size_t, 3>> slots(n);
  std::vector<int> filled(n, 0);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const auto t = static_cast<std::size_t>(edges[i].second);
    slots[t][static_cast<std::size_t>(filled[t]++)] = i;
  }

  std::deque<std::int32_t> queue;
  auto mark = [&](std::int32_t t) {
    auto& v = f.pelvis_triangle_moves[static_cast<std::size_t>(t)];
    if (v || !in_cut[static_cast<std::size_t>(t)]) return;
    v = 1;
    queue.push_back(t);
  };
  const DirectionalIndex index(m, model.head_center_mm);
  for (std::size_t e = 0; e < s.size(); ++e) {
    if (!f.triangle_moves[e]) continue;
    const Eigen::Vector3d d = s.centroid(e) - model.head_center_mm;
    if (d.norm() <= 0.0) continue;
    std::int32_t hit = -1;
    if (index.first_hit(model.head_center_mm, d.normalized(), s.centroid(e), 0.0, false, &hit) &&
        hit >= 0)
      mark(hit);
  }
  while (!queue.empty()) {
    const auto t = static_cast<std::size_t>(queue.front());
    queue.pop_front();
    for (const std::size_t i : slots[t]) {
      const std::uint64_t key = edges[i].first;
      for (std::size_t j = i; j > 0 && edges[j - 1].first == key; --j) mark(edges[j - 1].second);
      for (std::size_t j = i + 1; j < edges.size() && edges[j].first == key; ++j)
        mark(edges[j].second);
    }
  }
}

}  // namespace

Fragment cut_fragment(const JointModel& model, LabelVolume* labels, const Cut& cut) {
  Fragment f;
  f.cut = cut;
  const JointSurface& s = model.surface;
  f.triangle_moves.assign(s.size(), 0);
  std::size_t inside = 0;
  for (std::size_t e = 0; e < s.size(); ++e) {
    f.triangle_moves[e] = cut.inside(s.centroid(e));
    inside += f.triangle_moves[e];
  }
  if (inside == 0)
    throw InputError(fmt::format("the cut (centre {:.1f}, {:.1f}, {:.1f} mm, radius {:.1f} mm) "
                                 "misses the acetabulum: none of its {} joint-surface triangles is "
                                 "inside; check osteotomy.center and osteotomy.radius_mm",
                                 cut.center_mm.x(), cut.center_mm.y(), cut.center_mm.z(),
                                 cut.radius_mm, s.size()));
  if (model.pelvis_surface_mm.triangle_count() > 0) {
    cut_pelvis_surface(model, f);
    if (std::count(f.pelvis_triangle_moves.begin(), f.pelvis_triangle_moves.end(), 1) == 0)
      throw InputError(fmt::format(
          "the cut leaves no fragment: none of the pelvis surface's {} triangles inside it is "
          "connected to the acetabulum (the surface the joint-surface triangles inside the cut "
          "face); check osteotomy.center and osteotomy.radius_mm",
          model.pelvis_surface_mm.triangle_count()));
  }
  if (!labels) return f;
  const VolumeGeometry& g = labels->geometry;
  const Eigen::Matrix3d hip_to_lps = model.hip_to_patient.topLeftCorner<3, 3>();
  const Eigen::Vector3d c_lps = model.hip_to_patient.block<3, 1>(0, 3);
  const Eigen::Matrix3d lps_to_hip = hip_to_lps.transpose();
  auto hip_of = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return Eigen::Vector3d(lps_to_hip * (g.to_lps(Eigen::Vector3d(i, j, k)) - c_lps));
  };
  // Seeds: pelvis voxels just behind each fragment triangle (1-3 mm beyond the surface).
  std::deque<std::int64_t> queue;
  auto& v = labels->data;
  for (std::size_t e = 0; e < s.size(); ++e) {
    if (!f.triangle_moves[e]) continue;
    for (double depth : {0.5, 1.0, 2.0, 3.0}) {
      const Eigen::Vector3d p_hip = s.centroid(e) - depth * s.normal[e];
      const Eigen::Vector3d x = g.to_index(hip_to_lps * p_hip + c_lps);
      const auto i = static_cast<std::int64_t>(std::lround(x.x())),
                 j = static_cast<std::int64_t>(std::lround(x.y())),
                 k = static_cast<std::int64_t>(std::lround(x.z()));
      if (!g.inside(i, j, k)) continue;
      const std::int64_t idx = g.index(i, j, k);
      if (v[static_cast<std::size_t>(idx)] == label_pelvis && cut.inside(hip_of(i, j, k))) {
        v[static_cast<std::size_t>(idx)] = label_fragment;
        queue.push_back(idx);
      }
    }
  }
  const std::int64_t nx = g.dims[0], ny = g.dims[1];
  while (!queue.empty()) {
    const std::int64_t idx = queue.front();
    queue.pop_front();
    ++f.voxels;
    const std::int64_t i = idx % nx, j = (idx / nx) % ny, k = idx / (nx * ny);
    const std::int64_t nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k},
                                   {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
    for (const auto& q : nb) {
      if (!g.inside(q[0], q[1], q[2])) continue;
      const std::int64_t n = g.index(q[0], q[1], q[2]);
      if (v[static_cast<std::size_t>(n)] != label_pelvis || !cut.inside(hip_of(q[0], q[1], q[2])))
        continue;
      v[static_cast<std::size_t>(n)] = label_fragment;
      queue.push_back(n);
    }
  }
  if (f.voxels == 0)
    throw InputError("the cut leaves no fragment: no pelvis bone inside it is connected to the "
                     "acetabulum; check osteotomy.center and osteotomy.radius_mm");
  return f;
}

}  // namespace coxa
