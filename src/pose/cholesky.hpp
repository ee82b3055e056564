// In-place Cholesky factorisation and solve of a small dense SPD system (n <= 6), written
// once for host and device: the CPU analysis and both sweep backends use this code.
#pragma once
#include <cmath>

#include "pose/hd.hpp"

namespace coxa::detail {

// Factors the row-major n x n SPD matrix a (lower triangle used) into L L^T in place.
// Returns false if a pivot is not positive (the matrix is not positive definite).
COXA_HD bool cholesky_factor(double* a, int n) {
  for (int j = 0; j < n; ++j) {
    double d = a[j * n + j];
    for (int k = 0; k < j; ++k) d -= a[j * n + k] * a[j * n + k];
    if (!(d > 0.0)) return false;  // also catches NaN
    const double ljj = sqrt(d);
    a[j * n + j] = ljj;
    for (int i = j + 1; i < n; ++i) {
      double s = a[i * n + j];
      for (int k = 0; k < j; ++k) s -= a[i * n + k] * a[j * n + k];
      a[i * n + j] = s / ljj;
    }
  }
  return true;
}

// Solves L L^T x = b with the factor from cholesky_factor; b is overwritten by x.
COXA_HD void cholesky_solve(const double* l, int n, double* b) {
  for (int i = 0; i < n; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= l[i * n + k] * b[k];
    b[i] = s / l[i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= l[k * n + i] * b[k];
    b[i] = s / l[i * n + i];
  }
}

}  // namespace coxa::detail
