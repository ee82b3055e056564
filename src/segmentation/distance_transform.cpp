// Exact squared Euclidean distance transform (Felzenszwalb and Huttenlocher's lower envelope
// of parabolas), one axis at a time, with the voxel spacing of each axis. Used to erode a
// joined pelvis-femur component and to find the femoral surface facing the pelvis.
#include <cmath>
#include <limits>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

// d[p] = min_q w2 (p - q)^2 + f[q] over the sites with finite f.
class LineTransform {
 public:
  explicit LineTransform(std::int64_t n)
      : v_(static_cast<std::size_t>(n)), z_(static_cast<std::size_t>(n) + 1) {}

  void operator()(const float* f, std::int64_t n, double w2, float* d) {
    std::int64_t k = -1;
    for (std::int64_t q = 0; q < n; ++q) {
      if (f[q] == inf) continue;
      const double fq = static_cast<double>(f[q]) + w2 * static_cast<double>(q * q);
      while (k >= 0) {
        const std::int64_t p = v_[static_cast<std::size_t>(k)];
        const double s = (fq - (static_cast<double>(f[p]) + w2 * static_cast<double>(p * p))) /
                         (2.0 * w2 * static_cast<double>(q - p));
        if (s <= z_[static_cast<std::size_t>(k)]) {
          --k;
          continue;
        }
        ++k;
        v_[static_cast<std::size_t>(k)] = q;
        z_[static_cast<std::size_t>(k)] = s;
        break;
      }
      if (k < 0) {
        k = 0;
        v_[0] = q;
        z_[0] = -std::numeric_limits<double>::infinity();
      }
    }
    if (k < 0) {
      std::fill(d, d + n, inf);
      return;
    }
    z_[static_cast<std::size_t>(k) + 1] = std::numeric_limits<double>::infinity();
    std::size_t j = 0;
    for (std::int64_t p = 0; p < n; ++p) {
      while (z_[j + 1] < static_cast<double>(p)) ++j;
      const auto dp = static_cast<double>(p - v_[j]);
      d[p] = static_cast<float>(w2 * dp * dp + static_cast<double>(f[v_[j]]));
    }
  }

 private:
  std::vector<std::int64_t> v_;
  std::vector<double> z_;
};

// Transforms every line along `axis` (1 or 2) in place. Lines are gathered in blocks of
// neighbouring i so each cache line fetched from the strided axis is used whole.
void transform_axis(std::vector<float>& dist, const Grid& grid, int axis, double w2, int threads) {
  constexpr std::int64_t block = 16;
  const std::int64_t n0 = grid.n[0], n1 = grid.n[1], n2 = grid.n[2];
  const std::int64_t len = axis == 1 ? n1 : n2;
  const std::int64_t stride = axis == 1 ? n0 : n0 * n1;
  const std::int64_t outer = axis == 1 ? n2 : n1;  // the other axis, split over the threads
  for_chunks(outer, threads, [&](std::int64_t, std::int64_t o0, std::int64_t o1) {
    LineTransform line(len);
    std::vector<float> in(static_cast<std::size_t>(block * len)),
        out(static_cast<std::size_t>(block * len));
    for (std::int64_t o = o0; o < o1; ++o) {
      const std::int64_t base = axis == 1 ? o * n0 * n1 : o * n0;
      for (std::int64_t i0 = 0; i0 < n0; i0 += block) {
        const std::int64_t bw = std::min(block, n0 - i0);
        for (std::int64_t t = 0; t < len; ++t) {
          const float* src = dist.data() + base + t * stride + i0;
          for (std::int64_t b = 0; b < bw; ++b) in[static_cast<std::size_t>(b * len + t)] = src[b];
        }
        for (std::int64_t b = 0; b < bw; ++b)
          line(in.data() + b * len, len, w2, out.data() + b * len);
        for (std::int64_t t = 0; t < len; ++t) {
          float* dst = dist.data() + base + t * stride + i0;
          for (std::int64_t b = 0; b < bw; ++b) dst[b] = out[static_cast<std::size_t>(b * len + t)];
        }
      }
    }
  });
}

}  // namespace

std::vector<float> squared_distance_to_background(const std::vector<std::uint8_t>& mask,
                                                  const Grid& grid, const Eigen::Vector3d& spacing,
                                                  int threads) {
  std::vector<float> dist(grid.count());
  const std::int64_t n0 = grid.n[0];
  const double s0 = spacing[0];
  // Axis 0 directly from the mask: distance to the nearest background voxel in the row.
  for_chunks(grid.rows(), threads, [&](std::int64_t, std::int64_t r0, std::int64_t r1) {
    for (std::int64_t r = r0; r < r1; ++r) {
      const std::uint8_t* m = mask.data() + r * n0;
      float* d = dist.data() + r * n0;
      std::int64_t last = -1;
      for (std::int64_t i = 0; i < n0; ++i) {
        if (m[i] == 0) last = i;
        d[i] = last < 0 ? inf : static_cast<float>(s0 * static_cast<double>(i - last));
      }
      last = -1;
      for (std::int64_t i = n0 - 1; i >= 0; --i) {
        if (m[i] == 0) last = i;
        if (last >= 0)
          d[i] = std::min(d[i], static_cast<float>(s0 * static_cast<double>(last - i)));
        d[i] = d[i] == inf ? inf : d[i] * d[i];
      }
    }
  });
  if (grid.n[1] > 1) transform_axis(dist, grid, 1, spacing[1] * spacing[1], threads);
  if (grid.n[2] > 1) transform_axis(dist, grid, 2, spacing[2] * spacing[2], threads);
  return dist;
}

}  // namespace coxa::seg
