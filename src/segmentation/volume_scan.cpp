// One pass over the whole CT (bone count, bounding box, where bone and body lie along the
// patient's left-right axis), the midline estimate, and the bone mask of the analysed side.
#include <cmath>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

// HU >= threshold as an integer comparison on the int16 data.
std::int32_t integer_threshold(double threshold_hu) {
  return static_cast<std::int32_t>(std::clamp(std::ceil(threshold_hu), -40000.0, 40000.0));
}

constexpr std::int16_t body_hu = -500;  // air below, any tissue above

double quantile_x(const std::vector<std::int64_t>& hist, double x0, double q) {
  std::int64_t total = 0;
  for (auto c : hist) total += c;
  const auto target = static_cast<std::int64_t>(q * static_cast<double>(total));
  std::int64_t run = 0;
  for (std::size_t b = 0; b < hist.size(); ++b) {
    run += hist[b];
    if (run > target) return x0 + static_cast<double>(b) + 0.5;
  }
  return x0 + static_cast<double>(hist.size());
}

double fraction_beyond(const std::vector<std::int64_t>& hist, double x0, double x, bool below) {
  std::int64_t total = 0, part = 0;
  for (std::size_t b = 0; b < hist.size(); ++b) {
    const double xb = x0 + static_cast<double>(b) + 0.5;
    total += hist[b];
    if (below ? xb < x : xb > x) part += hist[b];
  }
  return total > 0 ? static_cast<double>(part) / static_cast<double>(total) : 0.0;
}

}  // namespace

VolumeScan scan_volume(const Context& ctx) {
  const HuVolume& ct = *ctx.ct;
  const auto& dims = ct.geometry.dims;
  const Grid whole{{0, 0, 0}, dims};
  const Frame frame = ctx.frame(whole);
  const Eigen::Vector3d xs = frame.step.row(0).transpose();
  double x_min = frame.origin.x(), x_max = x_min;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = frame.at((c & 1) ? static_cast<double>(dims[0] - 1) : 0.0,
                                       (c & 2) ? static_cast<double>(dims[1] - 1) : 0.0,
                                       (c & 4) ? static_cast<double>(dims[2] - 1) : 0.0);
    x_min = std::min(x_min, p.x());
    x_max = std::max(x_max, p.x());
  }
  VolumeScan scan;
  scan.x0 = std::floor(x_min);
  const auto bins = static_cast<std::size_t>(std::floor(x_max) - scan.x0) + 2;
  const std::int32_t thr = integer_threshold(ctx.threshold_hu);

  struct Partial {
    std::int64_t bone = 0;
    Index3 first{0, 0, 0}, last{-1, -1, -1};
    std::vector<std::int64_t> bone_x, body_x;
  };
  const std::int64_t chunks = chunk_count(dims[2]);
  std::vector<Partial> parts(static_cast<std::size_t>(chunks));
  const auto bin_of = [&](double x) {
    const double b = std::clamp(x - scan.x0, 0.0, static_cast<double>(bins - 1));
    return static_cast<std::size_t>(b);
  };
  for_chunks(dims[2], ctx.threads, [&](std::int64_t c, std::int64_t k0, std::int64_t k1) {
    Partial& p = parts[static_cast<std::size_t>(c)];
    p.bone_x.assign(bins, 0);
    p.body_x.assign(bins, 0);
    p.first = {dims[0], dims[1], dims[2]};
    for (std::int64_t k = k0; k < k1; ++k)
      for (std::int64_t j = 0; j < dims[1]; ++j) {
        const std::int16_t* row = ct.data.data() + whole.index(0, j, k);
        const double x_row =
            frame.origin.x() + xs[1] * static_cast<double>(j) + xs[2] * static_cast<double>(k);
        std::int64_t lo = -1, hi = -1;
        for (std::int64_t i = 0; i < dims[0]; ++i) {
          if (row[i] < thr) continue;
          if (lo < 0) lo = i;
          hi = i;
          ++p.bone;
          ++p.bone_x[bin_of(x_row + xs[0] * static_cast<double>(i))];
        }
        if (lo >= 0) {
          p.first = {std::min(p.first[0], lo), std::min(p.first[1], j), std::min(p.first[2], k)};
          p.last = {std::max(p.last[0], hi), std::max(p.last[1], j), std::max(p.last[2], k)};
        }
        // The body's extent needs no full count: every other row of every other slice.
        if ((j | k) & 1) continue;
        for (std::int64_t i = 0; i < dims[0]; ++i)
          if (row[i] > body_hu) ++p.body_x[bin_of(x_row + xs[0] * static_cast<double>(i))];
      }
  });
  scan.bone_x.assign(bins, 0);
  scan.body_x.assign(bins, 0);
  scan.bone_first = {dims[0], dims[1], dims[2]};
  scan.bone_last = {-1, -1, -1};
  for (const auto& p : parts) {
    scan.bone_voxels += p.bone;
    for (std::size_t b = 0; b < bins; ++b) {
      scan.bone_x[b] += p.bone_x[b];
      scan.body_x[b] += p.body_x[b];
    }
    if (p.bone == 0) continue;
    for (int a = 0; a < 3; ++a) {
      scan.bone_first[a] = std::min(scan.bone_first[a], p.first[a]);
      scan.bone_last[a] = std::max(scan.bone_last[a], p.last[a]);
    }
  }
  // The two faces of the index axis nearest the patient's left-right axis: air there means the
  // whole width of the body is in the field of view.
  int ax = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(ct.geometry.direction(0, a)) > std::abs(ct.geometry.direction(0, ax))) ax = a;
  const int u = ax == 0 ? 1 : 0, w = ax == 2 ? 1 : 2;
  for (int side = 0; side < 2; ++side) {
    std::int64_t body = 0;
    Index3 at{0, 0, 0};
    at[ax] = side == 0 ? 0 : dims[ax] - 1;
    for (std::int64_t b = 0; b < dims[w]; ++b)
      for (std::int64_t a = 0; a < dims[u]; ++a) {
        at[u] = a;
        at[w] = b;
        if (ct.at(at[0], at[1], at[2]) > body_hu) ++body;
      }
    const double frac = static_cast<double>(body) / static_cast<double>(dims[u] * dims[w]);
    (side == 0 ? scan.body_on_low_face : scan.body_on_high_face) = frac;
  }
  return scan;
}

std::optional<double> estimate_midline(const VolumeScan& scan) {
  std::int64_t body = 0;
  for (auto c : scan.body_x) body += c;
  std::optional<double> mid;
  // Air on both lateral faces: the body is whole and its median is the midline.
  if (body > 0 && scan.body_on_low_face < 0.1 && scan.body_on_high_face < 0.1)
    mid = quantile_x(scan.body_x, scan.x0, 0.5);
  // Else bone spanning more than one hemipelvis and femur can (about 200 mm) holds both hips.
  else if (quantile_x(scan.bone_x, scan.x0, 0.99) - quantile_x(scan.bone_x, scan.x0, 0.01) > 260)
    mid = quantile_x(scan.bone_x, scan.x0, 0.5);
  if (!mid) return std::nullopt;
  // Both hips lie some 80-100 mm from the midline: without bone well out on both sides, the
  // field of view holds one hip, whose position says nothing about the midline.
  constexpr double hip_offset_mm = 50;
  if (fraction_beyond(scan.bone_x, scan.x0, *mid - hip_offset_mm, true) < 0.05 ||
      fraction_beyond(scan.bone_x, scan.x0, *mid + hip_offset_mm, false) < 0.05)
    return std::nullopt;
  return mid;
}

BoneBox extract_bone_box(const Context& ctx, const VolumeScan& scan,
                         const std::optional<SideCut>& cut) {
  const HuVolume& ct = *ctx.ct;
  const Grid whole{{0, 0, 0}, ct.geometry.dims};
  const Frame frame = ctx.frame(whole);
  const Eigen::Vector3d xs = frame.step.row(0).transpose();
  const std::int32_t thr = integer_threshold(ctx.threshold_hu);
  const auto kept = [&](std::int16_t hu, double x) {
    return hu >= thr && (!cut || cut->sign * (x - cut->x_cut) < 0);
  };
  const auto x_of_row = [&](std::int64_t j, std::int64_t k) {
    return frame.origin.x() + xs[1] * static_cast<double>(j) + xs[2] * static_cast<double>(k);
  };
  // Pass 1: bounding box of the kept bone.
  const Index3 f = scan.bone_first, l = scan.bone_last;
  const std::int64_t nk = l[2] - f[2] + 1;
  struct Partial {
    std::int64_t voxels = 0;
    Index3 first{0, 0, 0}, last{-1, -1, -1};
  };
  std::vector<Partial> parts(static_cast<std::size_t>(chunk_count(nk)));
  for_chunks(nk, ctx.threads, [&](std::int64_t c, std::int64_t a, std::int64_t b) {
    Partial& p = parts[static_cast<std::size_t>(c)];
    p.first = whole.n;
    for (std::int64_t k = f[2] + a; k < f[2] + b; ++k)
      for (std::int64_t j = f[1]; j <= l[1]; ++j) {
        const std::int16_t* row = ct.data.data() + whole.index(0, j, k);
        const double x_row = x_of_row(j, k);
        for (std::int64_t i = f[0]; i <= l[0]; ++i) {
          if (!kept(row[i], x_row + xs[0] * static_cast<double>(i))) continue;
          ++p.voxels;
          p.first = {std::min(p.first[0], i), std::min(p.first[1], j), std::min(p.first[2], k)};
          p.last = {std::max(p.last[0], i), std::max(p.last[1], j), std::max(p.last[2], k)};
        }
      }
  });
  BoneBox box;
  Index3 first = whole.n, last{-1, -1, -1};
  for (const auto& p : parts) {
    if (p.voxels == 0) continue;
    box.voxels += p.voxels;
    for (int a = 0; a < 3; ++a) {
      first[a] = std::min(first[a], p.first[a]);
      last[a] = std::max(last[a], p.last[a]);
    }
  }
  if (box.voxels == 0) return box;
  // Pass 2: the mask in the bounding box padded by one voxel of background.
  box.grid = whole.sub(first, last, {1, 1, 1});
  const Grid& g = box.grid;
  assign_buffer(box.mask, g.count());
  for_chunks(g.n[2], ctx.threads, [&](std::int64_t, std::int64_t a, std::int64_t b) {
    for (std::int64_t k = a; k < b; ++k)
      for (std::int64_t j = 0; j < g.n[1]; ++j) {
        const std::int16_t* row = ct.data.data() + whole.index(g.lo[0], g.lo[1] + j, g.lo[2] + k);
        const double x_row =
            x_of_row(g.lo[1] + j, g.lo[2] + k) + xs[0] * static_cast<double>(g.lo[0]);
        std::uint8_t* out = box.mask.data() + g.index(0, j, k);
        for (std::int64_t i = 0; i < g.n[0]; ++i)
          out[i] = kept(row[i], x_row + xs[0] * static_cast<double>(i)) ? 1 : 0;
      }
  });
  return box;
}

}  // namespace coxa::seg
