// Binary erosion by one voxel, row-wise so the compiler vectorises it. Voxels outside the box
// count as foreground: bone cut by the field of view is not eaten from the cut.
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

// out = in AND in shifted by -1 and +1 along axis 0, within one row.
void and_along_row(const std::uint8_t* in, std::uint8_t* out, std::int64_t n) {
  if (n == 1) {
    out[0] = in[0];
    return;
  }
  out[0] = in[0] & in[1];
  for (std::int64_t i = 1; i + 1 < n; ++i) out[i] = in[i - 1] & in[i] & in[i + 1];
  out[n - 1] = in[n - 2] & in[n - 1];
}

}  // namespace

void erode(std::vector<std::uint8_t>& mask, const Grid& grid, bool cube, int threads,
           std::vector<std::uint8_t>& scratch) {
  const std::int64_t n0 = grid.n[0], n1 = grid.n[1], n2 = grid.n[2];
  const std::int64_t s1 = n0, s2 = n0 * n1;
  if (scratch.size() != mask.size()) assign_buffer(scratch, mask.size());
  std::vector<std::uint8_t>& tmp = scratch;
  // Values are 0/1 throughout, so AND is the minimum.
  for (auto& v : mask) v = v != 0;
  if (!cube) {
    // Cross: the voxel and its six face neighbours.
    for_chunks(n2, threads, [&](std::int64_t, std::int64_t k0, std::int64_t k1) {
      for (std::int64_t k = k0; k < k1; ++k)
        for (std::int64_t j = 0; j < n1; ++j) {
          const std::uint8_t* c = mask.data() + j * s1 + k * s2;
          const std::uint8_t* ym = j > 0 ? c - s1 : c;
          const std::uint8_t* yp = j + 1 < n1 ? c + s1 : c;
          const std::uint8_t* zm = k > 0 ? c - s2 : c;
          const std::uint8_t* zp = k + 1 < n2 ? c + s2 : c;
          std::uint8_t* o = tmp.data() + j * s1 + k * s2;
          and_along_row(c, o, n0);
          for (std::int64_t i = 0; i < n0; ++i) o[i] &= ym[i] & yp[i] & zm[i] & zp[i];
        }
    });
    mask.swap(tmp);
    return;
  }
  // Cube: separably along x, then y, then z.
  for_chunks(grid.rows(), threads, [&](std::int64_t, std::int64_t r0, std::int64_t r1) {
    for (std::int64_t r = r0; r < r1; ++r)
      and_along_row(mask.data() + r * n0, tmp.data() + r * n0, n0);
  });
  for (int axis = 1; axis < 3; ++axis) {
    const std::int64_t stride = axis == 1 ? s1 : s2, len = axis == 1 ? n1 : n2;
    std::vector<std::uint8_t>& src = axis == 1 ? tmp : mask;
    std::vector<std::uint8_t>& dst = axis == 1 ? mask : tmp;
    for_chunks(n2, threads, [&](std::int64_t, std::int64_t k0, std::int64_t k1) {
      for (std::int64_t k = k0; k < k1; ++k)
        for (std::int64_t j = 0; j < n1; ++j) {
          const std::int64_t t = axis == 1 ? j : k;
          const std::uint8_t* c = src.data() + j * s1 + k * s2;
          const std::uint8_t* m = t > 0 ? c - stride : c;
          const std::uint8_t* p = t + 1 < len ? c + stride : c;
          std::uint8_t* o = dst.data() + j * s1 + k * s2;
          for (std::int64_t i = 0; i < n0; ++i) o[i] = m[i] & c[i] & p[i];
        }
    });
  }
  mask.swap(tmp);
}

}  // namespace coxa::seg
