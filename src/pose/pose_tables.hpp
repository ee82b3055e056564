// The per-pose sweep's read-only side (pose_solve.hpp says what the whole is): the triangle
// tables, a pose's frame, each spring's weight at the pose, the strains, the per-pose bit sets
// and totals. Host and device code (COXA_HD).
#pragma once
#include <cmath>
#include <cstdint>

#include "pose/hd.hpp"
#include "coxa/solve_status.hpp"

namespace coxa::detail {

// How a pass moves the stiffness sums to the next active set (solver.update): by whichever of
// moving the changed rows and rebuilding over the next set's rows costs fewer rows (the sweep,
// every backend alike), or always one way - solve_contact's "reassemble" (rebuild) and
// "subtract" (move: subtract and add back the changed springs, the seed's way).
enum SumsUpdate : int { kSumsCheaper = 0, kSumsRebuild = 1, kSumsMove = 2 };

// Read-only triangle tables of one model and fragment, in "moving first" order: triangles
// [0, n_moving) move with the fragment, [n_moving, n) stay with the pelvis. Host or device
// pointers (the CUDA backend copies the host tables once per model).
struct PoseTablesView {
  int n = 0, n_moving = 0;
  const double* k_hat = nullptr;     // n rows of 21: exact element stiffness about o, h = 1
  const double* k_check = nullptr;   // n rows of 21: one spring at the circumcentre, h = 1
  long long k_row_stride = 21;       // doubles between rows of k_hat (and of k_check)
  const double* b_normal = nullptr;  // n x 6: [n, (c - o) x n]
  const double *ox = nullptr, *oy = nullptr, *oz = nullptr;  // centroid - o, mm
  const double *nx = nullptr, *ny = nullptr, *nz = nullptr;  // unit spring normal
  const double *cx = nullptr, *cy = nullptr, *cz = nullptr;  // circumcentre - o, mm
  const double* area_mm2 = nullptr;
  const double* thickness_mm = nullptr;  // measured h0; nullptr: h = radial - head radius
  const double* radial0_mm = nullptr;    // |centroid - head centre|, unmoved
  // contact.initial_gap = "articular": the cartilage c = h0 - g0 of each row (g0 the measured
  // articular gap), so that the gap at a pose is the measured spring length less c
  // (row_gap_at); nullptr: "closed", every spring starts touching (g = 0).
  const double* cartilage_mm = nullptr;
  // Models from cartilage layers: the longest spring each row may reach at a pose and still be
  // on the articular surface, max_gap_mm + its cartilage (h0 - g0): the joint space that
  // max_gap_mm bounds is the articular gap there, not the bone-to-bone length (physics.md,
  // "Models from meshes"); nullptr: every row's limit is max_gap_mm.
  const double* max_length_mm = nullptr;
  const double* facing0 = nullptr;       // normal . unit(head centre - centroid), unmoved
  const std::uint64_t* set_key = nullptr;  // Zobrist key per triangle
  const std::int32_t* model_index = nullptr;  // table row -> triangle of the model (fields)
  double center_mm[3] = {0, 0, 0};       // o
  double head_center_mm[3] = {0, 0, 0};
  double head_radius_mm = 0, max_gap_mm = 0, cos_max_normal = 0;
  double constant_thickness_mm = 0;      // > 0: every spring uses this h
  double min_thickness_mm = 0;
  double kn_h = 0;                       // normal stiffness per area times h, MPa
  int ndof = 6;                          // 6: all pelvis DOFs; 3: translation only
  double contact_tolerance = 1e-4, zero_mode_ratio = 1e-6;
  int max_iterations = 100;
  int sums_update = kSumsCheaper;
  double force_n[3] = {0, 0, 0}, force_point_mm[3] = {0, 0, 0};
};

// Lowest set bit and population count of a bit-set word, on host and device.
COXA_HD int lowest_bit(std::uint32_t x) {
#if defined(__CUDA_ARCH__)
  return __ffs(static_cast<int>(x)) - 1;
#else
  return __builtin_ctz(x);
#endif
}
COXA_HD int bit_count(std::uint32_t x) {
#if defined(__CUDA_ARCH__)
  return __popc(x);
#else
  return __builtin_popcount(x);
#endif
}

// max/min without fmax's NaN rules, which compilers turn into library calls on the host.
COXA_HD double max_of(double a, double b) { return a > b ? a : b; }
COXA_HD double min_of(double a, double b) { return a < b ? a : b; }

// Rows per shared-memory tile of the GPU's lockstep passes (a multiple of 32: whole bit-set
// words); the CPU's fused path walks its passes in the same tiles.
inline constexpr int kStrainTileRows = 256;
// Rows per shared-memory tile of the GPU's weights and update passes (a multiple of 32); the
// CPU's fused path moves its sums in the same tiles, so it adds them in the same order.
inline constexpr int kWeightsTileRows = 64;

// One pose: rotation R (row-major) about o and translation t; the femoral head centre in the
// fragment's unmoved frame, so a moving triangle needs no rotation to measure its gap.
struct PoseFrame {
  double r[9];
  double t[3];
  double head_moving[3];  // R^T (H - o - t)
  double head_fixed[3];   // H - o
};

COXA_HD PoseFrame make_pose_frame(const PoseTablesView& v, const double* r, const double* t) {
  PoseFrame f;
  for (int i = 0; i < 9; ++i) f.r[i] = r[i];
  double d[3];
  for (int i = 0; i < 3; ++i) {
    f.t[i] = t[i];
    f.head_fixed[i] = v.head_center_mm[i] - v.center_mm[i];
    d[i] = f.head_fixed[i] - t[i];
  }
  for (int i = 0; i < 3; ++i) f.head_moving[i] = r[0 * 3 + i] * d[0] + r[1 * 3 + i] * d[1] + r[2 * 3 + i] * d[2];
  return f;
}

// The spring weight 1/h of triangle e at this pose, 0 when it has left the femoral articular
// surface (gap not in (0, max_gap], or turned away from the head) - as posed_model decides.
// The head centre comes as three scalars: a GPU keeps them in registers, where a pointer
// chosen per row would put both frames' copies in local memory.
// Triangle e's offset d from the head centre (hx, hy, hz), |d|, and its cartilage gap at this
// pose: the one computation weight_at and candidate_weight_at share, so that they agree bit for
// bit (the updates remove what the weights pass added).
struct TriangleGap {
  double dx, dy, dz, radial, measured;
};
COXA_HD TriangleGap triangle_gap(const PoseTablesView& v, double hx, double hy, double hz, int e) {
  TriangleGap g;
  g.dx = hx - v.ox[e], g.dy = hy - v.oy[e], g.dz = hz - v.oz[e];
  g.radial = sqrt(g.dx * g.dx + g.dy * g.dy + g.dz * g.dz);
  g.measured = v.thickness_mm ? v.thickness_mm[e] + (g.radial - v.radial0_mm[e]) : g.radial - v.head_radius_mm;
  return g;
}
// The articular gap g of row e at this pose (contact.initial_gap = "articular"; v.cartilage_mm
// set): it moves with the spring length exactly as the thickness does, g = measured - c.
COXA_HD double row_gap_at(const PoseTablesView& v, double hx, double hy, double hz, int e) {
  return triangle_gap(v, hx, hy, hz, e).measured - v.cartilage_mm[e];
}

// The femoral head centre in each group's frame (PoseFrame's), for the gap of a row in the
// strain passes (the loop keeps a copy: the passes are not given the frame).
struct GapHeads {
  double m[3], f[3];
};
COXA_HD double row_gap(const PoseTablesView& v, const GapHeads& h, int e) {
  const bool mv = e < v.n_moving;
  return row_gap_at(v, mv ? h.m[0] : h.f[0], mv ? h.m[1] : h.f[1], mv ? h.m[2] : h.f[2], e);
}

// The spring weight 1/h for a gap (the constant thickness, if set, instead).
COXA_HD double weight_of_gap(const PoseTablesView& v, double measured) {
  const double h = v.constant_thickness_mm > 0 ? v.constant_thickness_mm : max_of(measured, v.min_thickness_mm);
  return 1.0 / h;
}
COXA_HD double weight_at(const PoseTablesView& v, double hx, double hy, double hz, int e) {
  const TriangleGap g = triangle_gap(v, hx, hy, hz, e);
  // Turned away: n.d / |d| < cos limit, compared as n.d < limit |d| (no FP64 division; a
  // zero |d| keeps the triangle either way, as the quotient's NaN did).
  const double facing_times_radial = v.nx[e] * g.dx + v.ny[e] * g.dy + v.nz[e] * g.dz;
  const double limit = v.max_length_mm ? v.max_length_mm[e] : v.max_gap_mm;
  const bool keep = g.measured > 0.0 && g.measured <= limit &&
                    !(facing_times_radial < min_of(v.cos_max_normal, v.facing0[e] - 1e-12) * g.radial);
  return keep ? weight_of_gap(v, g.measured) : 0.0;
}
// The weight of a triangle known to be a candidate at this pose (its bit is set in the pose's
// candidate, active or next words): weight_at's 1/h without its tests. The updates and the
// pressures need only this; the tests cost a third of weight_at.
COXA_HD double candidate_weight_at(const PoseTablesView& v, double hx, double hy, double hz, int e) {
  if (v.constant_thickness_mm > 0) return weight_of_gap(v, 0.0);
  return weight_of_gap(v, triangle_gap(v, hx, hy, hz, e).measured);
}
COXA_HD double weight_from(const PoseTablesView& v, const double* hc, int e) {
  return weight_at(v, hc[0], hc[1], hc[2], e);
}
COXA_HD double triangle_weight(const PoseTablesView& v, const PoseFrame& f, int e) {
  const bool m = e < v.n_moving;
  return weight_at(v, m ? f.head_moving[0] : f.head_fixed[0], m ? f.head_moving[1] : f.head_fixed[1],
                   m ? f.head_moving[2] : f.head_fixed[2], e);
}
COXA_HD double candidate_weight(const PoseTablesView& v, const PoseFrame& f, int e) {
  const bool m = e < v.n_moving;
  return candidate_weight_at(v, m ? f.head_moving[0] : f.head_fixed[0], m ? f.head_moving[1] : f.head_fixed[1],
                             m ? f.head_moving[2] : f.head_fixed[2], e);
}

// The pose's displacement in one frame (u about o', global axes; or vm = T^T u, the fragment's
// frame) as six scalars. The strain passes choose the frame per bit-set word, not through a
// pointer per row: on a GPU that pointer put both copies in local memory and the passes read
// them from there for every triangle (seen in the PTX as ld.local in the hot loop).
struct Disp6 {
  double x0, x1, x2, x3, x4, x5;
};
COXA_HD Disp6 disp_of(const double* x) { return Disp6{x[0], x[1], x[2], x[3], x[4], x[5]}; }

// Normal relative displacement of a triangle with strain row b (= [n, (c - o) x n]).
// On a GPU the row is read as three 16-byte loads: every strain table there is 16-byte aligned
// (cudaMalloc'ed, or a shared tile declared so, rows of 48 bytes).
COXA_HD double strain_of(const double* b, const Disp6& x) {
#if defined(__CUDA_ARCH__)
  const double2* p = reinterpret_cast<const double2*>(b);
  const double2 b01 = p[0], b23 = p[1], b45 = p[2];
  return b01.x * x.x0 + b01.y * x.x1 + b23.x * x.x2 + b23.y * x.x3 + b45.x * x.x4 + b45.y * x.x5;
#endif
  return b[0] * x.x0 + b[1] * x.x1 + b[2] * x.x2 + b[3] * x.x3 + b[4] * x.x4 + b[5] * x.x5;
}
// The strain a decision and a pressure use: delta_n, less the row's articular gap when the
// option is on (p = k max(0, delta_n - g)).
COXA_HD double row_strain(const PoseTablesView& v, int e, const Disp6& u, const Disp6& vm, const GapHeads& h) {
  const double* b = v.b_normal + static_cast<long long>(e) * 6;
  const double d = e < v.n_moving ? strain_of(b, vm) : strain_of(b, u);
  return v.cartilage_mm ? d - row_gap(v, h, e) : d;
}

// Calls fn(e, delta_e) for the rows e of [b0, b1) (within one bit-set word, b0 its first row)
// whose bit is set in `rows`, in row order, every row against the displacement of its frame.
template <class Fn>
COXA_HD void word_normal_strains(const PoseTablesView& v, int b0, int b1, std::uint32_t rows, const Disp6& u,
                                 const Disp6& vm, Fn&& fn) {
  const double* b = v.b_normal + static_cast<long long>(b0) * 6;
  // A whole word of one frame with every row in it (the usual word of a pass: most springs
  // are candidates and stay active) runs without a test and branch per row: the same calls
  // in the same order, a quarter fewer instructions per row on a GPU.
  // (One loop per frame, not a reference chosen between them: on a GPU that would put both
  // displacements in local memory.)
  if (rows == 0xffffffffu && b1 - b0 == 32) {
    if (b1 <= v.n_moving) {
      for (int k = 0; k < 32; ++k, b += 6) fn(b0 + k, strain_of(b, vm));
      return;
    }
    if (b0 >= v.n_moving) {
      for (int k = 0; k < 32; ++k, b += 6) fn(b0 + k, strain_of(b, u));
      return;
    }
  }
  if (b1 <= v.n_moving) {
    for (int e = b0; e < b1; ++e, b += 6)
      if ((rows >> (e - b0)) & 1u) fn(e, strain_of(b, vm));
  } else if (b0 >= v.n_moving) {
    for (int e = b0; e < b1; ++e, b += 6)
      if ((rows >> (e - b0)) & 1u) fn(e, strain_of(b, u));
  } else {
    for (int e = b0; e < b1; ++e, b += 6)
      if ((rows >> (e - b0)) & 1u) fn(e, e < v.n_moving ? strain_of(b, vm) : strain_of(b, u));
  }
}

// word_normal_strains with the strain of row_strain: delta_n - g with the articular gap (one
// uniform branch on the table: the closed option runs the loops above unchanged).
template <class Fn>
COXA_HD void word_strains(const PoseTablesView& v, int b0, int b1, std::uint32_t rows, const Disp6& u,
                          const Disp6& vm, const GapHeads& h, Fn&& fn) {
  if (v.cartilage_mm) {
    word_normal_strains(v, b0, b1, rows, u, vm, [&](int e, double d) { fn(e, d - row_gap(v, h, e)); });
    return;
  }
  word_normal_strains(v, b0, b1, rows, u, vm, fn);
}

// Bit sets over the table rows: word i of a set lives at words[i * stride] (stride 1 on the
// CPU; the number of poses on the GPU, so neighbouring threads read neighbouring words).
struct PoseBits {
  std::uint32_t* candidate;  // w_e > 0 at this pose
  std::uint32_t* active;
  std::uint32_t* next;
  long long stride;
};

COXA_HD int bit_words(int n) { return (n + 31) / 32; }

// Per-pose totals (host and device; the host turns them into PoseOutcome).
struct PoseTotals {
  SolveStatus status = SolveStatus::ok;
  int iterations = 0;
  int ambiguous_springs = 0;
  int rescans = 0;  // active-set passes decided twice (loop_scan_finish); a cost, not an answer
  int reverts = 0;  // changes of loop_scan reverted as within the tolerance (diagnostic)
  double peak_pressure_mpa = 0, mean_pressure_mpa = 0, contact_area_mm2 = 0;
};

}  // namespace coxa::detail
