// Boxes of the CT grid and their LPS frames.
#include <cmath>

#include "segmentation/segmentation_detail.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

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

void assign_buffer(std::vector<std::uint8_t>& buffer, std::size_t n, std::uint8_t value) {
#if defined(__linux__)
  constexpr std::size_t huge = 2u << 20;
  if (n >= 4 * huge && buffer.capacity() < n) {
    std::vector<std::uint8_t>().swap(buffer);
    buffer.reserve(n);
    // Advice only: where the kernel does not take it, the buffer just faults in 4 KiB pages.
    const auto begin = reinterpret_cast<std::uintptr_t>(buffer.data());
    const std::uintptr_t start = (begin + huge - 1) & ~(huge - 1);
    if (start < begin + n)
      madvise(reinterpret_cast<void*>(start), begin + n - start, MADV_HUGEPAGE);
  }
#endif
  buffer.assign(n, value);
}

}  // namespace coxa::seg
