// The zero-stiffness check of a contact (docs/physics.md section 3), written once for host and
// device so the single analysis, the CPU sweep and the CUDA sweep make the same decision from
// the same numbers.
//
// Normal-only springs on a spherical surface all point through the sphere's centre, so with
// rotations free the pelvis can turn about that centre at no cost: K is singular in exact
// arithmetic, and any solve returns an arbitrary rotation. On a triangulated sphere the flat
// facets leave a small spurious stiffness that shrinks with refinement, so the exact element
// K cannot tell a meshed sphere from a slightly aspherical joint. The check therefore uses
// one spring per triangle at its circumcentre (exactly through the centre on a meshed sphere:
// the tables' k_check) and compares, scale-free:
//   translation: lambda_min(Ktt) / lambda_max(Ktt)
//   rotation:    lambda_min(S) / (lambda_max(Ktt) L^2), S = Krr - Krt Ktt^-1 Ktr the rotational
//                stiffness about the elastic centre, L^2 = second/area - |first/area|^2 the
//                area-weighted mean squared distance of the check springs from their centroid.
// Both are independent of the reference point.
#pragma once
#include "pose/cholesky.hpp"
#include "pose/hd.hpp"
#include "pose/sym3_eigen.hpp"

namespace coxa::detail {

COXA_HD double min3(const double* v) { return fmin(v[0], fmin(v[1], v[2])); }
COXA_HD double max3(const double* v) { return fmax(v[0], fmax(v[1], v[2])); }

// k_full: row-major 6x6 check matrix; first[3], second: area moments of the active check
// springs; rotations: false when only the translation DOFs are free.
COXA_HD double zero_mode_ratio(const double* k_full, double area, const double* first,
                               double second, bool rotations) {
  if (!(area > 0.0)) return 0.0;
  double ktt[9], krr[9], ktr[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      ktt[i * 3 + j] = k_full[i * 6 + j];
      ktr[i * 3 + j] = k_full[i * 6 + 3 + j];
      krr[i * 3 + j] = k_full[(3 + i) * 6 + 3 + j];
    }
  double eig[3];
  sym3_eigenvalues(ktt, eig);
  const double tmax = max3(eig);
  if (!(tmax > 0.0)) return 0.0;
  const double translation_ratio = min3(eig) / tmax;
  if (!rotations || translation_ratio <= 0.0) return translation_ratio;
  // Ktt^-1 Ktr by Cholesky of Ktt (positive definite here: its eigenvalues are > 0).
  double l[9] = {ktt[0], ktt[1], ktt[2], ktt[3], ktt[4], ktt[5], ktt[6], ktt[7], ktt[8]};
  if (!cholesky_factor(l, 3)) return 0.0;
  double x[9];  // columns: Ktt^-1 Ktr
  for (int c = 0; c < 3; ++c) {
    double b[3] = {ktr[0 * 3 + c], ktr[1 * 3 + c], ktr[2 * 3 + c]};
    cholesky_solve(l, 3, b);
    for (int i = 0; i < 3; ++i) x[i * 3 + c] = b[i];
  }
  double schur[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = krr[i * 3 + j];
      for (int k = 0; k < 3; ++k) s -= ktr[k * 3 + i] * x[k * 3 + j];
      schur[i * 3 + j] = s;
    }
  // Symmetrise: rounding leaves S a hair asymmetric; the eigen solver reads the upper half.
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) schur[i * 3 + j] = schur[j * 3 + i] = 0.5 * (schur[i * 3 + j] + schur[j * 3 + i]);
  const double m[3] = {first[0] / area, first[1] / area, first[2] / area};
  const double l2 = second / area - (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
  if (!(l2 > 0.0)) return 0.0;
  sym3_eigenvalues(schur, eig);
  return fmin(translation_ratio, min3(eig) / (tmax * l2));
}

}  // namespace coxa::detail
