// Is what was labelled femur a proximal femur? Its surface facing the pelvis must be a sphere
// of femoral-head size whose ball is femur, near the top of the femur. This rejects a field of
// view without a femur (an erosion split of the pelvis alone cuts flat or ragged faces) and a
// pelvis paired with the wrong bone.
#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr std::uint8_t pelvis = 1, femur = 2;
constexpr double reach_mm = 8.0;        // femoral surface this close to the pelvis faces it
constexpr double shaft_band_mm = 15.0;  // the femur's lowest part, for its lateral offset

struct Sphere {
  Eigen::Vector3d c{0, 0, 0};
  double r = 0;
  double rms = 0;
  std::size_t inliers = 0;
};

// Algebraic fit |p|^2 = 2 c.p + k, then Gauss-Newton on |p - c| - r (the algebraic fit is
// biased on a cap), on the points flagged in `use`.
Sphere fit(const std::vector<Eigen::Vector3d>& pts, const std::vector<char>& use) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (use[i]) {
      mean += pts[i];
      ++n;
    }
  Sphere s;
  if (n < 4) return s;
  mean /= static_cast<double>(n);
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d atb = Eigen::Vector4d::Zero();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector3d q = pts[i] - mean;
    const Eigen::Vector4d row(2 * q.x(), 2 * q.y(), 2 * q.z(), 1.0);
    ata += row * row.transpose();
    atb += row * q.squaredNorm();
  }
  const Eigen::Vector4d x = ata.ldlt().solve(atb);
  Eigen::Vector3d c = x.head<3>();
  double r = std::sqrt(std::max(x[3] + c.squaredNorm(), 0.0));
  for (int it = 0; it < 8; ++it) {
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (!use[i]) continue;
      const Eigen::Vector3d d = pts[i] - mean - c;
      const double len = d.norm();
      if (len <= 0) continue;
      const Eigen::Vector4d jr(-d.x() / len, -d.y() / len, -d.z() / len, -1.0);
      jtj += jr * jr.transpose();
      jtr += jr * (len - r);
    }
    const Eigen::Vector4d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) break;
    c += step.head<3>();
    r += step[3];
    if (step.norm() < 1e-6) break;
  }
  s.c = c + mean;
  s.r = std::abs(r);
  double ss = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (use[i]) {
      const double e = (pts[i] - s.c).norm() - s.r;
      ss += e * e;
    }
  s.rms = std::sqrt(ss / static_cast<double>(n));
  s.inliers = n;
  return s;
}

// Refit on the points within `tol` of the previous sphere: the surface near the pelvis also
// holds bits of the neck and of the rim region.
Sphere robust_fit(const std::vector<Eigen::Vector3d>& pts, double tol) {
  std::vector<char> use(pts.size(), 1);
  Sphere s;
  for (int round = 0; round < 6; ++round) {
    s = fit(pts, use);
    if (s.inliers < 4) return s;
    for (std::size_t i = 0; i < pts.size(); ++i)
      use[i] = std::abs((pts[i] - s.c).norm() - s.r) < tol ? 1 : 0;
  }
  return fit(pts, use);
}

}  // namespace

HeadCheck check_femoral_head(const Context& ctx, const Grid& grid,
                             const std::vector<std::uint8_t>& labels) {
  HeadCheck out;
  const Frame frame = ctx.frame(grid);
  const auto& n = grid.n;
  Index3 ff = n, fl{-1, -1, -1}, pf = n, pl{-1, -1, -1};
  double f_min_z = std::numeric_limits<double>::infinity(), f_max_z = -f_min_z;
  out.femur_min_x = f_min_z;
  out.femur_max_x = -f_min_z;
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const std::uint8_t v = labels[grid.index(i, j, k)];
        if (v == 0) continue;
        const Index3 at{i, j, k};
        auto& lo = v == femur ? ff : pf;
        auto& hi = v == femur ? fl : pl;
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], at[a]);
          hi[a] = std::max(hi[a], at[a]);
        }
        if (v == femur) {
          const Eigen::Vector3d p =
              frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
          f_min_z = std::min(f_min_z, p.z());
          f_max_z = std::max(f_max_z, p.z());
          out.femur_min_x = std::min(out.femur_min_x, p.x());
          out.femur_max_x = std::max(out.femur_max_x, p.x());
        }
      }
  if (fl[0] < 0 || pl[0] < 0) {
    out.why = "no femur or no pelvis";
    return out;
  }
  // The femoral surface within reach of the pelvis: distances to the pelvis in the part of the
  // box where the femur's and the pelvis's (widened) boxes overlap.
  Index3 pad{}, rf{}, rl{};
  for (int a = 0; a < 3; ++a) {
    pad[a] = static_cast<std::int64_t>(std::ceil(reach_mm / ctx.spacing[a])) + 1;
    rf[a] = std::max(ff[a], pf[a] - pad[a]);
    rl[a] = std::min(fl[a], pl[a] + pad[a]);
    if (rf[a] > rl[a]) {
      out.why = fmt::format("the femur comes nowhere within {:g} mm of the pelvis", reach_mm);
      return out;
    }
  }
  const Grid near = grid.sub(rf, rl, pad);
  const Index3 off{near.lo[0] - grid.lo[0], near.lo[1] - grid.lo[1], near.lo[2] - grid.lo[2]};
  std::vector<std::uint8_t> not_pelvis(near.count());
  for (std::int64_t k = 0; k < near.n[2]; ++k)
    for (std::int64_t j = 0; j < near.n[1]; ++j)
      for (std::int64_t i = 0; i < near.n[0]; ++i)
        not_pelvis[near.index(i, j, k)] =
            labels[grid.index(i + off[0], j + off[1], k + off[2])] == pelvis ? 0 : 1;
  const std::vector<float> d2 =
      squared_distance_to_background(not_pelvis, near, ctx.spacing, ctx.threads);
  const auto is_femur = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return i >= 0 && j >= 0 && k >= 0 && i < n[0] && j < n[1] && k < n[2] &&
           labels[grid.index(i, j, k)] == femur;
  };
  std::vector<Eigen::Vector3d> pts;
  const auto reach2 = static_cast<float>(reach_mm * reach_mm);
  for (std::int64_t k = rf[2]; k <= rl[2]; ++k)
    for (std::int64_t j = rf[1]; j <= rl[1]; ++j)
      for (std::int64_t i = rf[0]; i <= rl[0]; ++i) {
        if (labels[grid.index(i, j, k)] != femur) continue;
        if (d2[near.index(i - off[0], j - off[1], k - off[2])] > reach2) continue;
        if (is_femur(i - 1, j, k) && is_femur(i + 1, j, k) && is_femur(i, j - 1, k) &&
            is_femur(i, j + 1, k) && is_femur(i, j, k - 1) && is_femur(i, j, k + 1))
          continue;
        pts.push_back(
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
      }
  if (pts.size() < 30) {
    out.why = fmt::format("only {} femoral surface voxels face the pelvis", pts.size());
    return out;
  }
  // A fixed stride over the points (in index order) keeps the fit cheap.
  if (pts.size() > 20000) {
    const std::size_t stride = (pts.size() + 19999) / 20000;
    std::size_t m = 0;
    for (std::size_t i = 0; i < pts.size(); i += stride) pts[m++] = pts[i];
    pts.resize(m);
  }
  // A surface voxel's centre lies up to a voxel inside the surface along the coarsest axis, an
  // rms of up to voxel / sqrt(3) from that alone: the rms limit (0.8 voxel) leaves room for it
  // and for a labelling that is good to about a millimetre.
  const double voxel = ctx.spacing.maxCoeff();
  const Sphere s = robust_fit(pts, std::max(2.0, 2.0 * voxel));
  out.center = s.c;
  out.radius_mm = s.r;
  out.rms_mm = s.rms;
  const double inlier_fraction = static_cast<double>(s.inliers) / static_cast<double>(pts.size());
  // The head sizes the search covers (segmentation_detail.hpp), with 2 mm for the fit.
  if (s.inliers < 30 || !(s.r >= head_radius_min_mm - 2 && s.r <= head_radius_max_mm + 2) ||
      inlier_fraction < 0.5 ||
      s.rms > std::max(1.5, 0.8 * voxel)) {
    out.why = fmt::format(
        "the femoral surface facing the pelvis is not a femoral head (sphere fit: radius {:.1f} "
        "mm, rms {:.2f} mm, {:.0f} % of {} points)",
        s.r, s.rms, 100 * inlier_fraction, pts.size());
    return out;
  }
  // The ball inside the fitted surface must be femur.
  const double rb = 0.8 * s.r;
  Index3 bf{}, bl{};
  {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner =
          s.c + rb * Eigen::Vector3d((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
      const Eigen::Vector3d idx = ctx.ct->geometry.to_index(corner);
      lo = lo.cwiseMin(idx);
      hi = hi.cwiseMax(idx);
    }
    for (int a = 0; a < 3; ++a) {
      bf[a] = static_cast<std::int64_t>(std::floor(lo[a])) - grid.lo[a];
      bl[a] = static_cast<std::int64_t>(std::ceil(hi[a])) - grid.lo[a];
    }
  }
  std::int64_t total = 0, in_femur = 0, in_pelvis = 0;
  for (std::int64_t k = bf[2]; k <= bl[2]; ++k)
    for (std::int64_t j = bf[1]; j <= bl[1]; ++j)
      for (std::int64_t i = bf[0]; i <= bl[0]; ++i) {
        const Eigen::Vector3d p =
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        if ((p - s.c).squaredNorm() > rb * rb) continue;
        ++total;
        if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) continue;
        const std::uint8_t v = labels[grid.index(i, j, k)];
        in_femur += v == femur;
        in_pelvis += v == pelvis;
      }
  out.femur_fraction = total > 0 ? static_cast<double>(in_femur) / static_cast<double>(total) : 0;
  const double pelvis_fraction =
      total > 0 ? static_cast<double>(in_pelvis) / static_cast<double>(total) : 1;
  out.summary = fmt::format(
      "head r {:.1f} mm at ({:.1f}, {:.1f}, {:.1f}), rms {:.2f} mm, {} of {} points, ball {:.0f} % "
      "femur {:.0f} % pelvis, femur top {:.1f}",
      s.r, s.c.x(), s.c.y(), s.c.z(), s.rms, s.inliers, pts.size(), 100 * out.femur_fraction,
      100 * pelvis_fraction, f_max_z);
  if (out.femur_fraction < 0.7 || pelvis_fraction > 0.05) {
    out.why = fmt::format(
        "the sphere fitted to the femoral surface facing the pelvis (radius {:.1f} mm) is not "
        "filled by the femur ({:.0f} % femur, {:.0f} % pelvis)",
        s.r, 100 * out.femur_fraction, 100 * pelvis_fraction);
    return out;
  }
  if (s.c.z() + s.r < f_max_z - 20) {
    out.why = fmt::format("the rounded part of the femur lies {:.0f} mm below the femur's top",
                          f_max_z - s.c.z() - s.r);
    return out;
  }
  // One pass over the femur: the mean x of its lowest part (the shaft or the trochanters,
  // lateral of the head), and how much of the femur above the head centre is head. A split
  // through the neck fits a sphere there too, but leaves most of the femur above it outside.
  double sum_x = 0;
  std::int64_t shaft = 0, above = 0, above_in_head = 0;
  const double head2 = (s.r + 2.0) * (s.r + 2.0);
  for (std::int64_t k = ff[2]; k <= fl[2]; ++k)
    for (std::int64_t j = ff[1]; j <= fl[1]; ++j)
      for (std::int64_t i = ff[0]; i <= fl[0]; ++i) {
        if (labels[grid.index(i, j, k)] != femur) continue;
        const Eigen::Vector3d p =
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        if (p.z() <= f_min_z + shaft_band_mm) {
          sum_x += p.x();
          ++shaft;
        }
        if (p.z() > s.c.z()) {
          ++above;
          above_in_head += (p - s.c).squaredNorm() <= head2;
        }
      }
  out.shaft_x = shaft > 0 ? sum_x / static_cast<double>(shaft) : s.c.x();
  const double head_share =
      above > 0 ? static_cast<double>(above_in_head) / static_cast<double>(above) : 0;
  out.summary +=
      fmt::format(", {:.0f} % of the femur above the centre in the head", 100 * head_share);
  if (head_share < 0.5) {
    out.why = fmt::format(
        "the rounded part of the femur (radius {:.1f} mm) is not its head: {:.0f} % of the femur "
        "above its centre lies outside it",
        s.r, 100 * (1 - head_share));
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace coxa::seg
