// The acetabular fragment: joint-surface triangles inside the cut, and the pelvis voxels
// inside the cut that are connected to the acetabulum (a flood fill from the bone just behind
// the joint surface, staying inside the cut), relabelled label_fragment.
#include <fmt/format.h>

#include <deque>

#include "coxa/error.hpp"
#include "coxa/osteotomy.hpp"

namespace coxa {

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
