// The Kawai rigid-body-spring element (physics.md section 1, seed eqs. 1-3).
//
// A point P on a contact triangle moves with the pelvis as u_P = u + theta x r, r = P - G,
// i.e. u_P = A(r) U with A(r) = [I, -[r]x] and U = [u, theta] at reference point G. In the
// triangle's local frame (t1, t2 tangent, n normal toward the femoral head) the relative
// displacement is delta = R A(r) U (the femur is fixed). With D = diag(ks, ks, kn) per unit
// area, B^T D B = A^T C A with C = R^T D R = ks I + (kn - ks) n n^T in global axes.
// B^T D B is quadratic in r, so the 3-point edge-midpoint rule integrates it exactly.
#pragma once
#include "pose/hd.hpp"
#include "pose/packed_sym6.hpp"
#include "pose/vec3.hpp"

namespace coxa::detail {

// Adds w * A(r)^T C A(r) to the packed 6x6 matrix k (21 entries), C = ks I + (kn - ks) n n^T.
COXA_HD void add_point_stiffness(Vec3 r, Vec3 n, double kn, double ks, double w, double* k) {
  double c[3][3];
  const double nv[3] = {n.x, n.y, n.z};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c[i][j] = (kn - ks) * nv[i] * nv[j] + (i == j ? ks : 0.0);
  // A = [I, -X] with X v = r x v.  Columns of -X: -X e_j = e_j x r.
  double a[3][6];
  const double rv[3] = {r.x, r.y, r.z};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = (i == j) ? 1.0 : 0.0;
  // e_j x r for j = x, y, z
  a[0][3] = 0.0;    a[1][3] = -rv[2]; a[2][3] = rv[1];
  a[0][4] = rv[2];  a[1][4] = 0.0;    a[2][4] = -rv[0];
  a[0][5] = -rv[1]; a[1][5] = rv[0];  a[2][5] = 0.0;
  double ca[3][6];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 6; ++j) ca[i][j] = c[i][0] * a[0][j] + c[i][1] * a[1][j] + c[i][2] * a[2][j];
  int idx = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      k[idx++] += w * (a[0][i] * ca[0][j] + a[1][i] * ca[1][j] + a[2][i] * ca[2][j]);
    }
}

// Exact element stiffness K_e = integral over triangle (p0, p1, p2) of B^T D B dA, written
// (not added) into k[21]. kn, ks: spring stiffness per unit area [N/mm^3]; g: reference point.
COXA_HD void element_stiffness(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 n, double area, double kn,
                               double ks, Vec3 g, double* k) {
  for (int i = 0; i < packed6_size; ++i) k[i] = 0.0;
  const double w = area / 3.0;
  add_point_stiffness(0.5 * (p0 + p1) - g, n, kn, ks, w, k);
  add_point_stiffness(0.5 * (p1 + p2) - g, n, kn, ks, w, k);
  add_point_stiffness(0.5 * (p2 + p0) - g, n, kn, ks, w, k);
}

// Displacement of the pelvis point at r = P - G for U = [u, theta]: u + theta x r.
COXA_HD Vec3 point_displacement(const double* u6, Vec3 r) {
  const Vec3 u{u6[0], u6[1], u6[2]};
  const Vec3 th{u6[3], u6[4], u6[5]};
  return u + cross(th, r);
}

}  // namespace coxa::detail
