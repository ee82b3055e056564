// Eigenvalues of a symmetric 3x3 matrix by cyclic Jacobi rotations, for host and device.
// Jacobi is used (not the closed-form trigonometric solution) because it keeps the small
// eigenvalues accurate relative to the large ones, which is what the zero-mode ratio needs.
#pragma once
#include <cmath>

#include "pose/hd.hpp"

namespace coxa::detail {

// a: row-major 3x3 symmetric (upper triangle read). Writes the eigenvalues (unsorted).
COXA_HD void sym3_eigenvalues(const double* a_in, double* eig) {
  double a[3][3] = {{a_in[0], a_in[1], a_in[2]}, {a_in[1], a_in[4], a_in[5]}, {a_in[2], a_in[5], a_in[8]}};
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (!(off > 1e-36 * diag)) break;  // converged (also stops on NaN)
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        const double apq = a[p][q];
        if (apq == 0.0) continue;
        // The rotation that zeroes a[p][q] (Golub & Van Loan, sym.schur2).
        const double tau = (a[q][q] - a[p][p]) / (2.0 * apq);
        const double t = (tau >= 0 ? 1.0 : -1.0) / (fabs(tau) + sqrt(1.0 + tau * tau));
        const double c = 1.0 / sqrt(1.0 + t * t), s = t * c;
        for (int k = 0; k < 3; ++k) {  // A <- A J (columns p, q)
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A <- J^T A (rows p, q)
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
      }
  }
  eig[0] = a[0][0];
  eig[1] = a[1][1];
  eig[2] = a[2][2];
}

}  // namespace coxa::detail
