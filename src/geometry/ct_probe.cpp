#include "geometry/ct_probe.hpp"

#include <algorithm>
#include <cmath>

namespace coxa::geometry {

double trilinear_hu(const HuVolume& ct, const Eigen::Vector3d& lps) {
  const VolumeGeometry& g = ct.geometry;
  const Eigen::Vector3d x = g.to_index(lps);
  const double fi = std::floor(x.x()), fj = std::floor(x.y()), fk = std::floor(x.z());
  const auto i = static_cast<std::int64_t>(fi), j = static_cast<std::int64_t>(fj),
             k = static_cast<std::int64_t>(fk);
  if (i < 0 || j < 0 || k < 0 || i + 1 >= g.dims[0] || j + 1 >= g.dims[1] || k + 1 >= g.dims[2])
    return -1000.0;
  const double u = x.x() - fi, v = x.y() - fj, w = x.z() - fk;
  auto at = [&](std::int64_t a, std::int64_t b, std::int64_t c) {
    return static_cast<double>(ct.data[static_cast<std::size_t>(g.index(a, b, c))]);
  };
  const double c00 = at(i, j, k) * (1 - u) + at(i + 1, j, k) * u;
  const double c10 = at(i, j + 1, k) * (1 - u) + at(i + 1, j + 1, k) * u;
  const double c01 = at(i, j, k + 1) * (1 - u) + at(i + 1, j, k + 1) * u;
  const double c11 = at(i, j + 1, k + 1) * (1 - u) + at(i + 1, j + 1, k + 1) * u;
  return (c00 * (1 - v) + c10 * v) * (1 - w) + (c01 * (1 - v) + c11 * v) * w;
}

double CtProbe::hu(const Eigen::Vector3d& lps) const { return trilinear_hu(ct_, lps); }

std::uint8_t CtProbe::label(const Eigen::Vector3d& lps) const {
  const VolumeGeometry& g = labels_.geometry;
  const Eigen::Vector3d x = g.to_index(lps);
  const auto i = static_cast<std::int64_t>(std::lround(x.x()));
  const auto j = static_cast<std::int64_t>(std::lround(x.y()));
  const auto k = static_cast<std::int64_t>(std::lround(x.z()));
  if (!g.inside(i, j, k)) return 0;
  return labels_.data[static_cast<std::size_t>(g.index(i, j, k))];
}

// Sub-voxel edge near r: the half-height crossing between the bone side's maximum and the
// joint space side's minimum within +-2 mm. `rising`: bone lies beyond r (pelvis edge).
double CtProbe::refine(const Eigen::Vector3d& c, const Eigen::Vector3d& d, double r,
                       bool rising) const {
  constexpr double window = 2.0, step = 0.1;
  constexpr int n = static_cast<int>(2 * window / step) + 1;
  double prof[n];
  for (int s = 0; s < n; ++s) prof[s] = hu(c + (r - window + s * step) * d);
  const int mid = n / 2;
  // Bone side: before r for the femur, after r for the pelvis.
  int hi = rising ? mid : 0, lo = rising ? 0 : mid;
  for (int s = 0; s < n; ++s) {
    const bool bone_side = rising ? s >= mid : s <= mid;
    if (bone_side && prof[s] > prof[hi]) hi = s;
    if (!bone_side && prof[s] < prof[lo]) lo = s;
  }
  const double half = 0.5 * (prof[hi] + prof[lo]);
  // Walk from the joint-space minimum toward the bone maximum to the first crossing.
  const int dir = hi > lo ? 1 : -1;
  for (int s = lo; s != hi; s += dir) {
    const double a = prof[s], b = prof[s + dir];
    if ((a - half) * (b - half) <= 0 && a != b) {
      const double t = (half - a) / (b - a);
      return r - window + (s + dir * t) * step;
    }
  }
  return r;
}

CtProbe::Edges CtProbe::edges(const Eigen::Vector3d& center, const Eigen::Vector3d& dir,
                              double r0, double r1) const {
  // A gap in the femur label no longer than this along the ray is the roughness of the label's
  // surface, not the neck: labels resampled from an oblique grid (prepare --labels) have
  // staircase teeth and pits a label voxel in size, and without this a ray that leaves the
  // femur through a pit and re-enters it was dropped, which stopped the centre-edge scan far
  // short of the rim. The edges are refined from the CT within +-2 mm of the label's
  // transition, so the labels are trusted to about that much anyway.
  constexpr double max_gap_in_femur_mm = 2.0;
  Edges e;
  const VolumeGeometry& g = labels_.geometry;
  const double step = 0.35 * std::min({g.spacing_mm.x(), g.spacing_mm.y(), g.spacing_mm.z()});
  bool in_femur = label(center + r0 * dir) == label_femur;
  if (!in_femur) return e;  // the ray does not start inside the head
  double left_at = -1;  // where the ray last left the femur label
  for (double r = r0; r <= r1; r += step) {
    const std::uint8_t l = label(center + r * dir);
    if (in_femur) {
      if (l != label_femur) {
        in_femur = false;
        left_at = r;
        e.femur_mm = refine(center, dir, r - 0.5 * step, false);
      }
    } else if (l == label_femur) {
      if (r - left_at > max_gap_in_femur_mm)
        return Edges{};  // re-entering the femur (the neck, the trochanter): not the head
      in_femur = true;
      e.femur_mm = -1;
    } else if (l == label_pelvis) {
      e.pelvis_mm = refine(center, dir, r - 0.5 * step, true);
      return e;
    }
  }
  return e;
}

}  // namespace coxa::geometry
