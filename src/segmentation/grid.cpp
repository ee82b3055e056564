// Boxes of the CT grid and their LPS frames.
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

Grid Grid::sub(const Index3& first, const Index3& last, const Index3& pad) const {
  Grid out;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t from = std::max<std::int64_t>(0, first[a] - pad[a]);
    const std::int64_t to = std::min<std::int64_t>(n[a] - 1, last[a] + pad[a]);
    out.lo[a] = lo[a] + from;
    out.n[a] = std::max<std::int64_t>(0, to - from + 1);
  }
  return out;
}

Frame Frame::of(const VolumeGeometry& geometry, const Grid& grid) {
  Frame f;
  f.step = geometry.direction * geometry.spacing_mm.asDiagonal();
  f.origin = geometry.to_lps(Eigen::Vector3d(static_cast<double>(grid.lo[0]),
                                             static_cast<double>(grid.lo[1]),
                                             static_cast<double>(grid.lo[2])));
  return f;
}

Faces Context::exterior_faces(const Grid& grid) const {
  Faces faces{};
  for (int a = 0; a < 3; ++a) {
    faces[a][0] = true;
    faces[a][1] = true;
  }
  const auto& dims = ct->geometry.dims;
  faces[cc_axis][0] = grid.lo[cc_axis] > 0;
  faces[cc_axis][1] = grid.lo[cc_axis] + grid.n[cc_axis] < dims[cc_axis];
  return faces;
}

}  // namespace coxa::seg
