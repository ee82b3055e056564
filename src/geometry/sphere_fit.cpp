// Least-squares sphere fit: linear (algebraic) start, then Gauss-Newton on the geometric
// residual |p - c| - r, which the algebraic fit biases on partial spheres (caps).
#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>

#include "coxa/error.hpp"
#include "coxa/geometry.hpp"

namespace coxa {

SphereFit fit_sphere(const std::vector<Eigen::Vector3d>& points) {
  const std::size_t n = points.size();
  if (n < 4)
    throw InputError(fmt::format("sphere fit needs at least 4 points; got {}", n));
  // Algebraic: |p|^2 = 2 c.p + (r^2 - |c|^2), linear in (c, k).
  Eigen::MatrixXd a(n, 4);
  Eigen::VectorXd b(n);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q = points[i] - mean;  // centred for conditioning
    a.row(static_cast<Eigen::Index>(i)) << 2 * q.x(), 2 * q.y(), 2 * q.z(), 1.0;
    b[static_cast<Eigen::Index>(i)] = q.squaredNorm();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 4)
    throw InputError("sphere fit: the points are coplanar or collinear; no sphere through them");
  const Eigen::Vector4d x = qr.solve(b);
  Eigen::Vector3d c = x.head<3>();
  double r = std::sqrt(std::max(x[3] + c.squaredNorm(), 0.0));
  // Gauss-Newton on geometric distances.
  for (int it = 0; it < 50; ++it) {
    Eigen::MatrixXd j(n, 4);
    Eigen::VectorXd res(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d d = points[i] - mean - c;
      const double len = d.norm();
      const auto row = static_cast<Eigen::Index>(i);
      res[row] = len - r;
      if (len > 0) j.row(row) << -d.x() / len, -d.y() / len, -d.z() / len, -1.0;
      else j.row(row) << 0, 0, 0, -1.0;
    }
    const Eigen::Vector4d step = j.colPivHouseholderQr().solve(-res);
    c += step.head<3>();
    r += step[3];
    if (step.norm() < 1e-12 * std::max(1.0, r)) break;
  }
  SphereFit fit;
  fit.center_mm = c + mean;
  fit.radius_mm = std::abs(r);
  double ss = 0;
  for (const auto& p : points) {
    const double e = (p - fit.center_mm).norm() - fit.radius_mm;
    ss += e * e;
  }
  fit.rms_residual_mm = std::sqrt(ss / static_cast<double>(n));
  fit.points_used = n;
  if (!fit.center_mm.allFinite() || !std::isfinite(fit.radius_mm))
    throw InputError("sphere fit did not converge to a finite sphere");
  return fit;
}

}  // namespace coxa
