#include "geometry/head_fit_ct.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

#include "coxa/error.hpp"

namespace coxa::geometry {

namespace {

// Boundary voxels of the femur within `depth_mm` of its most superior point, as LPS points.
std::vector<Eigen::Vector3d> proximal_femur_boundary(const LabelVolume& labels, double depth_mm) {
  const VolumeGeometry& g = labels.geometry;
  const auto [nx, ny, nz] = g.dims;
  double top = -1e300;
  std::vector<Eigen::Vector3d> pts;
  auto is_femur = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return g.inside(i, j, k) && labels.data[static_cast<std::size_t>(g.index(i, j, k))] == label_femur;
  };
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        if (labels.data[static_cast<std::size_t>(g.index(i, j, k))] != label_femur) continue;
        if (is_femur(i - 1, j, k) && is_femur(i + 1, j, k) && is_femur(i, j - 1, k) &&
            is_femur(i, j + 1, k) && is_femur(i, j, k - 1) && is_femur(i, j, k + 1))
          continue;
        const Eigen::Vector3d p = g.to_lps(Eigen::Vector3d(i, j, k));
        top = std::max(top, p.z());
        pts.push_back(p);
      }
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : pts)
    if (p.z() >= top - depth_mm) out.push_back(p);
  return out;
}

bool sphere_through(const Eigen::Vector3d* p, Eigen::Vector3d& c, double& r) {
  Eigen::Matrix3d a;
  Eigen::Vector3d b;
  for (int i = 0; i < 3; ++i) {
    a.row(i) = 2.0 * (p[i + 1] - p[0]).transpose();
    b[i] = p[i + 1].squaredNorm() - p[0].squaredNorm();
  }
  if (std::abs(a.determinant()) < 1e-9) return false;
  c = a.partialPivLu().solve(b);
  r = (p[0] - c).norm();
  return std::isfinite(r);
}

std::vector<Eigen::Vector3d> inliers_of(const std::vector<Eigen::Vector3d>& pts,
                                        const Eigen::Vector3d& c, double r, double tol) {
  std::vector<Eigen::Vector3d> in;
  for (const auto& p : pts)
    if (std::abs((p - c).norm() - r) < tol) in.push_back(p);
  return in;
}

}  // namespace

SphereFit fit_femoral_head(const LabelVolume& labels, const CtProbe& probe,
                           std::size_t* surface_points) {
  const VolumeGeometry& g = labels.geometry;
  const double voxel = g.spacing_mm.maxCoeff();
  std::vector<Eigen::Vector3d> pts = proximal_femur_boundary(labels, 70.0);
  if (pts.size() < 50)
    throw InputError(fmt::format("femoral head: the femur label has only {} surface voxels near "
                                 "its top; expected a femoral head", pts.size()));
  // Subsample for RANSAC (deterministic).
  std::vector<Eigen::Vector3d> sample;
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / 6000);
  for (std::size_t i = 0; i < pts.size(); i += stride) sample.push_back(pts[i]);
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::size_t> pick(0, sample.size() - 1);
  const double tol = std::max(1.0, 0.75 * voxel);
  std::size_t best_count = 0;
  Eigen::Vector3d best_c = Eigen::Vector3d::Zero();
  double best_r = 0;
  for (int it = 0; it < 1500; ++it) {
    Eigen::Vector3d p[4];
    for (auto& q : p) q = sample[pick(rng)];
    Eigen::Vector3d c;
    double r;
    if (!sphere_through(p, c, r) || r < 12.0 || r > 40.0) continue;
    std::size_t count = 0;
    for (const auto& q : sample) count += std::abs((q - c).norm() - r) < tol;
    if (count > best_count) {
      best_count = count;
      best_c = c;
      best_r = r;
    }
  }
  if (best_count < 30)
    throw InputError("femoral head: no sphere of 12-40 mm radius fits the top of the femur; "
                     "expected a rounded femoral head in the field of view");
  SphereFit fit = fit_sphere(inliers_of(sample, best_c, best_r, tol));
  fit = fit_sphere(inliers_of(sample, fit.center_mm, fit.radius_mm, tol));
  // Sub-voxel edges along rays from the centre; keep those near the sphere (not neck, fovea).
  const TriangleMesh dirs = make_spherical_cap(Eigen::Vector3d::Zero(), 1.0,
                                               Eigen::Vector3d::UnitZ(), 179.0, 30);
  std::vector<Eigen::Vector3d> edge_pts;
  for (int pass = 0; pass < 2; ++pass) {
    edge_pts.clear();
    for (const auto& d : dirs.vertices_mm) {
      const CtProbe::Edges e = probe.edges(fit.center_mm, d, 0.5 * fit.radius_mm,
                                           fit.radius_mm + 6.0);
      if (e.femur_mm > 0 && std::abs(e.femur_mm - fit.radius_mm) < (pass == 0 ? 2.0 : 1.0))
        edge_pts.push_back(fit.center_mm + e.femur_mm * d);
    }
    if (edge_pts.size() < 50) break;
    fit = fit_sphere(edge_pts);
  }
  if (surface_points) *surface_points = edge_pts.size();
  return fit;
}

}  // namespace coxa::geometry
