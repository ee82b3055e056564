// Symmetric 6x6 matrices stored as their 21 upper-triangle entries, row by row:
// (0,0) (0,1) ... (0,5) (1,1) ... (5,5). This is the layout of every element stiffness, the
// assembled stiffness, and the rows of the sweep's assembly product (docs/sweep-math.md).
#pragma once
#include "pose/hd.hpp"

namespace coxa::detail {

inline constexpr int packed6_size = 21;

// Index of entry (i, j), i <= j, in the packed upper triangle of an n x n matrix.
COXA_HD int packed_index(int i, int j, int n = 6) {
  if (i > j) {
    const int t = i;
    i = j;
    j = t;
  }
  return i * n - (i * (i - 1)) / 2 + (j - i);
}

// Expands a packed symmetric n x n matrix into a full row-major array a[n*n].
COXA_HD void unpack_sym(const double* packed, int n, double* full) {
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) full[i * n + j] = packed[packed_index(i, j, n)];
}

}  // namespace coxa::detail
