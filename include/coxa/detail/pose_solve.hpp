// The per-pose physics of the sweep, written once for host and device (COXA_HD): the CPU
// backend calls it in a loop over poses on its threads, the CUDA backend calls it with one
// GPU thread per pose. Formulation: ../shared/design/sweep-math.md. For a pose (R, t) about
// the rotation centre o:
//   w_e = 1 / h_e(pose) for springs that still face femoral cartilage, else 0
//   K   = T [sum_moving w_e Khat_e] T^T + sum_fixed w_e Khat_e,   T = blockdiag(R, R)
//   delta_n,e = b_e . V,  V = T^T U (moving) or U (fixed),  p_e = kn h_e0-free: kn_h w_e delta_e
// and the active set is pruned exactly as solve_contact does (src/mechanics/contact_solver.cpp:
// the same tolerance, the same single-change fallback on a cycle, the same ambiguity rule and
// statuses), so every backend and the direct path agree pose by pose.
//
// Memory per pose is two or three bits per triangle (candidate, active, next): delta_e and w_e
// are recomputed from the triangle tables when needed instead of stored, which is what lets a
// GPU run a million poses at once. Cycle detection keeps 64-bit Zobrist hashes of the active
// sets seen (a random key per triangle, XOR-ed), not the sets; two different sets share a hash
// with probability 2^-64 per comparison.
#pragma once
#include <cmath>
#include <cstdint>

#include "coxa/detail/cholesky.hpp"
#include "coxa/detail/hd.hpp"
#include "coxa/detail/packed_sym6.hpp"
#include "coxa/detail/zero_mode_check.hpp"

namespace coxa::detail {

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

// Active sets remembered for cycle detection (cycles longer than this end as not_converged).
inline constexpr int kPoseHistory = 128;
// A cycle whose flips are all this small relative to the largest |delta| is a boundary tie
// (as in solve_contact).
inline constexpr double kAmbiguousFraction = 1e-3;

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
COXA_HD double weight_at(const PoseTablesView& v, double hx, double hy, double hz, int e) {
  const double dx = hx - v.ox[e], dy = hy - v.oy[e], dz = hz - v.oz[e];
  const double radial = sqrt(dx * dx + dy * dy + dz * dz);
  const double measured = v.thickness_mm ? v.thickness_mm[e] + (radial - v.radial0_mm[e])
                                         : radial - v.head_radius_mm;
  const double facing = (v.nx[e] * dx + v.ny[e] * dy + v.nz[e] * dz) / radial;
  const bool keep = measured > 0.0 && measured <= v.max_gap_mm &&
                    !(facing < min_of(v.cos_max_normal, v.facing0[e] - 1e-12));
  const double h = v.constant_thickness_mm > 0 ? v.constant_thickness_mm
                                               : max_of(measured, v.min_thickness_mm);
  return keep ? 1.0 / h : 0.0;
}
COXA_HD double weight_from(const PoseTablesView& v, const double* hc, int e) {
  return weight_at(v, hc[0], hc[1], hc[2], e);
}
COXA_HD double triangle_weight(const PoseTablesView& v, const PoseFrame& f, int e) {
  const bool m = e < v.n_moving;
  return weight_at(v, m ? f.head_moving[0] : f.head_fixed[0], m ? f.head_moving[1] : f.head_fixed[1],
                   m ? f.head_moving[2] : f.head_fixed[2], e);
}

// The packed sums a pose's stiffness is built from (unrotated frame), and the area moments of
// the active check springs (moving ones unrotated, rotated when used).
struct PoseSums {
  double k_move[21], k_fix[21], c_move[21], c_fix[21];
  double area, first_move[3], first_fix[3], second;
  int active;               // springs in the set
  std::uint64_t set_hash;   // XOR of set_key over the set
};

COXA_HD void clear_sums(PoseSums& s) {
  for (int i = 0; i < 21; ++i) s.k_move[i] = s.k_fix[i] = s.c_move[i] = s.c_fix[i] = 0.0;
  s.area = s.second = 0.0;
  for (int i = 0; i < 3; ++i) s.first_move[i] = s.first_fix[i] = 0.0;
  s.active = 0;
  s.set_hash = 0;
}

// A group's additions to the sums over a range of rows, accumulated locally (registers on a
// GPU; the compiler need not assume they alias the tables) and added to the sums at the end.
struct GroupSums {
  double k[21], c[21];
  double area, f0, f1, f2, second;
  int count;
  std::uint64_t hash;
};

COXA_HD void clear_group(GroupSums& g) {
  for (int i = 0; i < 21; ++i) g.k[i] = g.c[i] = 0.0;
  g.area = g.f0 = g.f1 = g.f2 = g.second = 0.0;
  g.count = 0;
  g.hash = 0;
}

// Which sums a walk over rows adds: all of them, or (two walks over the same rows, so that a
// GPU thread holds 21 accumulators at a time instead of 42) first the stiffness with the
// moments, set membership and candidate bits, then the check springs' stiffness. Every sum sees
// the same additions in the same order either way (equal but for where a compiler fuses a
// multiply-add differently).
enum SumsPart : int { kAllSums = 0, kStiffnessSums = 1, kCheckSums = 2 };

// Adds (sign = +1) or removes (-1) row e with spring weight w: sign * w * (Khat_e, Kcheck_e)
// when kAssemble, and the area moments and set membership (those parts that kPart names).
template <bool kAssemble, int kPart = kAllSums>
COXA_HD void add_row(const PoseTablesView& v, int e, double w, double sign, GroupSums& g) {
  if (kAssemble) {
    const double sw = sign * w;
    const double* kh = v.k_hat + e * v.k_row_stride;
    const double* kc = v.k_check + e * v.k_row_stride;
    for (int i = 0; i < 21; ++i) {
      if (kPart != kCheckSums) g.k[i] += sw * kh[i];
      if (kPart != kStiffnessSums) g.c[i] += sw * kc[i];
    }
  }
  if (kPart == kCheckSums) return;
  const double a = sign * v.area_mm2[e];
  g.area += a;
  g.f0 += a * v.cx[e];
  g.f1 += a * v.cy[e];
  g.f2 += a * v.cz[e];
  g.second += a * (v.cx[e] * v.cx[e] + v.cy[e] * v.cy[e] + v.cz[e] * v.cz[e]);
  g.count += sign > 0 ? 1 : -1;
  g.hash ^= v.set_key[e];
}

template <int kPart = kAllSums>
COXA_HD void flush_group(const GroupSums& g, bool assembled, double* k, double* c, double* first, PoseSums& s) {
  if (assembled)
    for (int i = 0; i < 21; ++i) {
      if (kPart != kCheckSums) k[i] += g.k[i];
      if (kPart != kStiffnessSums) c[i] += g.c[i];
    }
  if (kPart == kCheckSums) return;
  s.area += g.area;
  first[0] += g.f0;
  first[1] += g.f1;
  first[2] += g.f2;
  s.second += g.second;
  s.active += g.count;
  s.set_hash ^= g.hash;
}

// full = T unpack(move) T^T + unpack(fix), T = blockdiag(R, R); row-major 6x6.
COXA_HD void rotated_sum(const double* move, const double* fix, const double* r, double* full) {
  double m[36];
  unpack_sym(move, 6, m);
  double tm[36];  // T M
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const int bi = i / 3 * 3, ri = i % 3;
      tm[i * 6 + j] = r[ri * 3 + 0] * m[(bi + 0) * 6 + j] + r[ri * 3 + 1] * m[(bi + 1) * 6 + j] +
                      r[ri * 3 + 2] * m[(bi + 2) * 6 + j];
    }
  unpack_sym(fix, 6, full);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const int bj = j / 3 * 3, rj = j % 3;
      full[i * 6 + j] += tm[i * 6 + bj + 0] * r[rj * 3 + 0] + tm[i * 6 + bj + 1] * r[rj * 3 + 1] +
                         tm[i * 6 + bj + 2] * r[rj * 3 + 2];
    }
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
COXA_HD double row_strain(const PoseTablesView& v, int e, const Disp6& u, const Disp6& vm) {
  const double* b = v.b_normal + static_cast<long long>(e) * 6;
  return e < v.n_moving ? strain_of(b, vm) : strain_of(b, u);
}

// Calls fn(e, delta_e) for the rows e of [b0, b1) (within one bit-set word, b0 its first row)
// whose bit is set in `rows`, in row order, every row against the displacement of its frame.
template <class Fn>
COXA_HD void word_strains(const PoseTablesView& v, int b0, int b1, std::uint32_t rows, const Disp6& u,
                          const Disp6& vm, Fn&& fn) {
  const double* b = v.b_normal + static_cast<long long>(b0) * 6;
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
  int status = 0;  // SolveStatus values
  int iterations = 0;
  int ambiguous_springs = 0;
  int rescans = 0;  // active-set passes decided twice (loop_scan_finish); a cost, not an answer
  int reverts = 0;  // changes of loop_scan reverted as within the tolerance (diagnostic)
  double peak_pressure_mpa = 0, mean_pressure_mpa = 0, contact_area_mm2 = 0;
};

// Status codes as in coxa::SolveStatus (contact_solver.hpp), repeated here for device code.
enum PoseStatus : int {
  kPoseOk = 0, kPoseNoContact = 1, kPoseZeroMode = 2, kPoseSingular = 3,
  kPoseNotConverged = 4, kPoseCycling = 5, kPoseNoSprings = 6
};

// Weights of triangles [e0, e1) of one group (all moving or all fixed; hc = the head centre
// in that group's frame). Accumulates into local copies (so the compiler need not assume the
// sums alias the tables) and ORs the candidate bits into their words.
template <bool kAssemble, int kPart = kAllSums>
COXA_HD void weights_rows(const PoseTablesView& v, const double* hc, int e0, int e1, GroupSums& g,
                          std::uint32_t* candidate, long long stride, double* w_out) {
  std::uint32_t word = 0;
  for (int e = e0; e < e1; ++e) {
    const double w = weight_from(v, hc, e);
    if (kPart != kCheckSums && w_out) w_out[e] = w;
    if (w > 0.0) {
      word |= 1u << (e & 31);
      add_row<kAssemble, kPart>(v, e, w, 1.0, g);
    }
    if ((e & 31) == 31 || e + 1 == e1) {
      if (kPart != kCheckSums) candidate[(e >> 5) * stride] |= word;
      word = 0;
    }
  }
}
template <bool kAssemble, int kPart = kAllSums>
COXA_HD void group_weights(const PoseTablesView& v, const double* hc, int e0, int e1,
                           double* k, double* c, double* first, PoseSums& s,
                           std::uint32_t* candidate, long long stride, double* w_out) {
  GroupSums g;
  clear_group(g);
  weights_rows<kAssemble, kPart>(v, hc, e0, e1, g, candidate, stride, w_out);
  flush_group<kPart>(g, kAssemble, k, c, first, s);
}

// Weights (and, with kAssemble, the stiffness sums) of rows [e0, e1), each group against the
// head centre in its own frame. A GPU block calls it once per shared-memory tile with a view
// that points into the tile; pose_weights calls it once for the whole table.
template <bool kAssemble, int kPart = kAllSums>
COXA_HD void weights_over(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits,
                          PoseSums& s, int e0, int e1, double* w_out) {
  const int m_end = e1 < v.n_moving ? e1 : v.n_moving;
  if (e0 < m_end)
    group_weights<kAssemble, kPart>(v, f.head_moving, e0, m_end, s.k_move, s.c_move, s.first_move, s,
                                    bits.candidate, bits.stride, w_out);
  const int f_begin = e0 > v.n_moving ? e0 : v.n_moving;
  if (f_begin < e1)
    group_weights<kAssemble, kPart>(v, f.head_fixed, f_begin, e1, s.k_fix, s.c_fix, s.first_fix, s,
                                    bits.candidate, bits.stride, w_out);
}

// Before the weights pass: no candidate yet. After it: every candidate starts active.
COXA_HD void clear_candidates(const PoseTablesView& v, const PoseBits& bits) {
  for (int wi = 0; wi < bit_words(v.n); ++wi) bits.candidate[wi * bits.stride] = 0u;
}
COXA_HD void activate_candidates(const PoseTablesView& v, const PoseBits& bits) {
  for (int wi = 0; wi < bit_words(v.n); ++wi) bits.active[wi * bits.stride] = bits.candidate[wi * bits.stride];
}

// Weights of every triangle at this pose: sets the candidate and active bits and the moments
// and hash; the stiffness sums are added here too when `assemble` (the fused path) - the
// batched CPU path gets them from one matrix product instead. w_out (if set) receives w_e.
// triangle_weight is the same rule for one triangle (used where a weight is needed again).
COXA_HD void pose_weights(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits,
                          bool assemble, PoseSums& s, double* w_out) {
  clear_sums(s);
  clear_candidates(v, bits);
  if (assemble)
    weights_over<true>(v, f, bits, s, 0, v.n, w_out);
  else
    weights_over<false>(v, f, bits, s, 0, v.n, w_out);
  activate_candidates(v, bits);
}

// The active-set iteration, as steps so that a GPU block can run its poses in lockstep and
// stage the tables of each pass through shared memory (kernels/sweep_device.cu); pose_iterate
// below runs the same steps for one pose over the whole table. A pass over a range [e0, e1)
// of rows needs e0 to be a multiple of 32 (whole bit-set words).
// Changed springs whose |strain| loop_scan keeps (the smallest ones), to revert those that turn
// out to lie within the tolerance.
inline constexpr int kNearRows = 4;

// What one pass's decision counts: the springs that change, the next set's size and hash, the
// largest change; the pass functions keep it in registers and store it into the loop at the end.
struct PassTally {
  int changes, n_next, worst_e;
  double worst;
  std::uint64_t next_hash;
  int n_near;                 // loop_scan: changed springs kept in near_e, smallest |strain| first
  int near_e[kNearRows];
  double near_abs[kNearRows];
};

struct PoseLoop {
  double load[6];
  std::uint64_t seen[kPoseHistory];
  int n_seen, it, status;
  bool single, converged, running;
  bool rebuild;  // this pass's sums are rebuilt over the next set, not moved (loop_update_begin)
  double u[6], vm[6];
  double scale, eps;  // of the current pass
  double min_abs;     // smallest |strain| of a candidate (loop_scan)
  PassTally tally;
  int rescans;        // passes loop_scan could not decide alone
  int reverts;        // changes loop_scan_finish reverted
  int ambiguous;      // springs of a boundary tie accepted as converged
  double peak, weighted, contact;  // the pressures' totals
};

COXA_HD void loop_begin(const PoseTablesView& v, const PoseFrame& f, const PoseSums& s, bool live,
                        PoseLoop& L) {
  const double* F = v.force_n;
  double arm[3];
  for (int i = 0; i < 3; ++i) arm[i] = v.force_point_mm[i] - (v.center_mm[i] + f.t[i]);
  L.load[0] = F[0];
  L.load[1] = F[1];
  L.load[2] = F[2];
  L.load[3] = arm[1] * F[2] - arm[2] * F[1];
  L.load[4] = arm[2] * F[0] - arm[0] * F[2];
  L.load[5] = arm[0] * F[1] - arm[1] * F[0];
  L.n_seen = 0;
  L.it = 0;
  L.single = L.converged = L.rebuild = false;
  L.ambiguous = 0;
  L.rescans = L.reverts = 0;
  L.status = live && s.active == 0 ? kPoseNoSprings : kPoseOk;
  L.running = live && s.active > 0;
  for (int i = 0; i < 6; ++i) L.u[i] = L.vm[i] = 0.0;
  L.peak = L.weighted = L.contact = 0.0;
}

// Starts pass `it` up to its linear system: remembers the set, checks for a zero-stiffness
// mode, and writes the pose's ndof x ndof stiffness (row-major, symmetric) into a and its load
// into b. Returns false (and stops the loop) when the pose is finished without a new solution.
COXA_HD bool loop_system(const PoseTablesView& v, const PoseFrame& f, const PoseSums& s, PoseLoop& L,
                         double* a, double* b) {
  if (++L.it > v.max_iterations) {
    L.running = false;
    return false;
  }
  bool present = false;  // seen.insert(active)
  for (int i = 0; i < L.n_seen; ++i) present = present || L.seen[i] == s.set_hash;
  if (!present && L.n_seen < kPoseHistory) L.seen[L.n_seen++] = s.set_hash;
  const double* r = f.r;
  const int nd = v.ndof;
  double full[36];
  rotated_sum(s.c_move, s.c_fix, r, full);
  double first[3];
  for (int i = 0; i < 3; ++i)
    first[i] = r[i * 3 + 0] * s.first_move[0] + r[i * 3 + 1] * s.first_move[1] +
               r[i * 3 + 2] * s.first_move[2] + s.first_fix[i];
  if (zero_mode_ratio(full, s.area, first, s.second, nd == 6) < v.zero_mode_ratio) {
    L.status = kPoseZeroMode;
    L.running = false;
    return false;
  }
  rotated_sum(s.k_move, s.k_fix, r, full);
  for (int i = 0; i < nd; ++i)
    for (int j = 0; j < nd; ++j) a[i * nd + j] = full[i * 6 + j];
  for (int i = 0; i < nd; ++i) b[i] = L.load[i];
  return true;
}

// The system of the pass could not be factored: the stiffness is not positive definite.
COXA_HD void loop_singular(PoseLoop& L) {
  L.status = kPoseSingular;
  L.running = false;
}

// The pass's solution x (ndof values) becomes the pose's displacement, in both frames.
COXA_HD void loop_take_solution(const PoseTablesView& v, const PoseFrame& f, PoseLoop& L, const double* x) {
  const double* r = f.r;
  for (int i = 0; i < 6; ++i) L.u[i] = i < v.ndof ? x[i] : 0.0;
  for (int i = 0; i < 3; ++i) {
    L.vm[i] = r[0 * 3 + i] * L.u[0] + r[1 * 3 + i] * L.u[1] + r[2 * 3 + i] * L.u[2];
    L.vm[3 + i] = r[0 * 3 + i] * L.u[3] + r[1 * 3 + i] * L.u[4] + r[2 * 3 + i] * L.u[5];
  }
  L.scale = 0.0;
}

// Starts pass `it` with the in-register factorization: the system, factored and solved.
// Returns false (and stops the loop) when the pose is finished without a new solution.
COXA_HD bool loop_solve(const PoseTablesView& v, const PoseFrame& f, const PoseSums& s, PoseLoop& L) {
  double a[36], b[6];
  if (!loop_system(v, f, s, L, a, b)) return false;
  if (!cholesky_factor(a, v.ndof)) {
    loop_singular(L);
    return false;
  }
  cholesky_solve(a, v.ndof, b);
  loop_take_solution(v, f, L, b);
  return true;
}

// Pass 1 over rows [e0, e1): the largest |strain| of the candidates (the tolerance is relative
// to it). With w and delta (a CPU), every strain is computed once in a dense loop and kept.
COXA_HD void loop_scale(const PoseTablesView& v, const PoseBits& bits, PoseLoop& L, int e0, int e1,
                        const double* w, double* delta) {
  double scale = L.scale;
  const Disp6 u = disp_of(L.u), vm = disp_of(L.vm);
  if (delta && w) {
    // One loop per frame, so each is a plain dense loop the compiler vectorises.
    const int split = v.n_moving < e0 ? e0 : v.n_moving < e1 ? v.n_moving : e1;
    for (int e = e0; e < split; ++e) {
      const double d = strain_of(v.b_normal + e * 6LL, vm);
      delta[e] = d;
      scale = max_of(scale, w[e] > 0.0 ? fabs(d) : 0.0);
    }
    for (int e = split; e < e1; ++e) {
      const double d = strain_of(v.b_normal + e * 6LL, u);
      delta[e] = d;
      scale = max_of(scale, w[e] > 0.0 ? fabs(d) : 0.0);
    }
  } else {
    // Dense over each word, in the same order on every GPU thread, so the table reads of a
    // warp's 32 poses are one broadcast instead of 32 scattered rows.
    for (int wi = e0 / 32; wi * 32 < e1; ++wi) {
      const std::uint32_t c = bits.candidate[wi * bits.stride];
      if (!c) continue;
      const int b0 = wi * 32, b1 = b0 + 32 < e1 ? b0 + 32 : e1;
      word_strains(v, b0, b1, c, u, vm, [&](int, double d) { scale = max_of(scale, fabs(d)); });
    }
  }
  L.scale = scale;
}

COXA_HD void loop_decide_begin(const PoseTablesView& v, const PoseSums& s, PoseLoop& L) {
  const double tol = v.contact_tolerance > 1e-12 ? v.contact_tolerance : 1e-12;
  L.eps = tol * L.scale;
  PassTally& t = L.tally;
  t.changes = t.n_next = t.n_near = 0;
  t.worst_e = -1;
  t.worst = -1.0;
  t.next_hash = s.set_hash;
}

// Keeps changed spring e among the kNearRows smallest |strain| (a sorted insertion, unrolled
// so the list stays in registers).
COXA_HD void keep_near(PassTally& t, int e, double a) {
  if (t.n_near == kNearRows && !(a < t.near_abs[kNearRows - 1])) return;
  int e_in = e;
  double a_in = a;
  for (int i = 0; i < kNearRows; ++i) {
    const bool slot = i >= t.n_near || a_in < t.near_abs[i];
    if (i < t.n_near && slot) {  // shift the larger one down the list
      const int e_out = t.near_e[i];
      const double a_out = t.near_abs[i];
      t.near_e[i] = e_in;
      t.near_abs[i] = a_in;
      e_in = e_out;
      a_in = a_out;
    } else if (i == t.n_near) {
      t.near_e[i] = e_in;
      t.near_abs[i] = a_in;
    }
  }
  if (t.n_near < kNearRows) ++t.n_near;
}

// One word of the next set: kept = candidate and (delta > eps, or active and delta >= -eps),
// given the word's `above` (delta > eps) and `holds` (delta >= -eps) bits; counts what changes
// and the largest change into the tally (and, kNear, the smallest changes) and writes the word.
template <bool kNear>
COXA_HD void decide_word(const PoseTablesView& v, const PoseBits& bits, PassTally& t, int wi, std::uint32_t c,
                         std::uint32_t act, std::uint32_t above, std::uint32_t holds, const Disp6& u,
                         const Disp6& vm, const double* delta) {
  const int b0 = wi * 32;
  const std::uint32_t nx = (above | (act & holds)) & c;
  std::uint32_t diff = nx ^ act;
  while (diff) {
    const int e = b0 + lowest_bit(diff);
    diff &= diff - 1;
    const double d = delta ? delta[e] : row_strain(v, e, u, vm);
    ++t.changes;
    t.next_hash ^= v.set_key[e];
    if (fabs(d) > t.worst) {
      t.worst = fabs(d);
      t.worst_e = e;
    }
    if (kNear) keep_near(t, e, fabs(d));
  }
  t.n_next += bit_count(nx);
  bits.next[wi * bits.stride] = nx;
}

// The decision passes' walk over the words of rows [e0, e1): fn(wi, c, b0, b1) for each word
// with candidates (c its candidate bits, [b0, b1) its rows); a word without any gets an empty
// next word.
template <class Fn>
COXA_HD void for_each_candidate_word(const PoseTablesView& v, const PoseBits& bits, int e0, int e1, Fn&& fn) {
  for (int wi = e0 / 32; wi * 32 < e1; ++wi) {
    const std::uint32_t c = bits.candidate[wi * bits.stride];
    if (!c) {
      bits.next[wi * bits.stride] = 0u;
      continue;
    }
    const int b0 = wi * 32;
    fn(wi, c, b0, b0 + 32 < v.n ? b0 + 32 : v.n);
  }
}

// Pass 2 over rows [e0, e1): the next set, what changes, the largest change.
COXA_HD void loop_decide(const PoseTablesView& v, const PoseBits& bits, PoseLoop& L, int e0, int e1,
                         const double* w, const double* delta) {
  const Disp6 u = disp_of(L.u), vm = disp_of(L.vm);  // registers, as in loop_scale
  const double eps = L.eps;
  const bool cached = delta && w;
  PassTally t = L.tally;
  for_each_candidate_word(v, bits, e0, e1, [&](int wi, std::uint32_t c, int b0, int b1) {
    // Branch-free over the word: kept = (d > eps) or (active and d >= -eps).
    std::uint32_t above = 0, holds = 0;
    const auto mark = [&](int e, double d) {
      above |= static_cast<std::uint32_t>(d > eps) << (e - b0);
      holds |= static_cast<std::uint32_t>(d >= -eps) << (e - b0);
    };
    if (cached)
      for (int e = b0; e < b1; ++e) mark(e, delta[e]);
    else
      word_strains(v, b0, b1, c, u, vm, mark);
    decide_word<false>(v, bits, t, wi, c, bits.active[wi * bits.stride], above, holds, u, vm,
                       cached ? delta : nullptr);
  });
  L.tally = t;
}

// Passes 1 and 2 in one, for a pose without a strain cache (a GPU thread): decides the next
// set against a zero tolerance while it finds the scale, the smallest |strain| of the
// candidates and the changed springs of smallest |strain|. A zero tolerance decides every
// spring as the real one (eps = tol x scale) does except those with |strain| <= eps, which the
// real rule leaves as they are (kept = d > eps or (active and d >= -eps) = active there); so
// loop_scan_finish reverts the changes of such springs and the decision is the real one - the
// same set, changes and largest change (a reverted change is never the largest of a pass that
// still changes something, its |strain| being below every real change's). Where more than
// kNearRows changes may need reverting, or the scale is not a number, the caller runs
// loop_decide_begin and loop_decide instead, which decide afresh.
COXA_HD void loop_scan_begin(const PoseTablesView& v, const PoseSums& s, PoseLoop& L) {
  loop_decide_begin(v, s, L);  // the tally
  L.eps = 0.0;
  L.min_abs = static_cast<double>(INFINITY);
}
COXA_HD void loop_scan(const PoseTablesView& v, const PoseBits& bits, PoseLoop& L, int e0, int e1) {
  const Disp6 u = disp_of(L.u), vm = disp_of(L.vm);
  double scale = L.scale, min_abs = L.min_abs;
  PassTally t = L.tally;
  for_each_candidate_word(v, bits, e0, e1, [&](int wi, std::uint32_t c, int b0, int b1) {
    std::uint32_t above = 0, holds = 0;
    word_strains(v, b0, b1, c, u, vm, [&](int e, double d) {
      const double a = fabs(d);
      scale = max_of(scale, a);
      min_abs = a < min_abs ? a : min_abs;  // a NaN strain is decided alike by both rules
      above |= static_cast<std::uint32_t>(d > 0.0) << (e - b0);
      holds |= static_cast<std::uint32_t>(d >= 0.0) << (e - b0);
    });
    decide_word<true>(v, bits, t, wi, c, bits.active[wi * bits.stride], above, holds, u, vm, nullptr);
  });
  L.scale = scale;
  L.min_abs = min_abs;
  L.tally = t;
}
// After loop_scan over all rows: sets eps and reverts the changes within it; returns false
// when the caller must decide the pass again with loop_decide.
COXA_HD bool loop_scan_finish(const PoseTablesView& v, const PoseBits& bits, PoseLoop& L) {
  const double tol = v.contact_tolerance > 1e-12 ? v.contact_tolerance : 1e-12;
  const double eps = tol * L.scale;
  L.eps = eps;
  if (L.min_abs > eps) return true;  // no candidate within the tolerance: nothing to revert
  PassTally& t = L.tally;
  if (!(eps >= 0.0) || (t.n_near == kNearRows && t.near_abs[kNearRows - 1] <= eps)) {
    ++L.rescans;  // NaN scale, or possibly more changes to revert than were kept
    return false;
  }
  for (int i = 0; i < t.n_near; ++i) {
    if (!(t.near_abs[i] <= eps)) break;  // sorted: the rest are real changes
    const int e = t.near_e[i], wi = e / 32;
    const std::uint32_t bit = 1u << (e % 32);
    const std::uint32_t act = bits.active[wi * bits.stride];
    std::uint32_t& nx = bits.next[wi * bits.stride];
    nx = (nx & ~bit) | (act & bit);
    --t.changes;
    ++L.reverts;
    t.n_next += (act & bit) ? 1 : -1;
    t.next_hash ^= v.set_key[e];
  }
  return true;
}

// After a cycle, change one spring per pass: the next set is the current one with the largest
// offender flipped.
COXA_HD void flip_worst_only(const PoseTablesView& v, const PoseBits& bits, const PoseSums& s, PoseLoop& L) {
  const int words = bit_words(v.n);
  for (int wi = 0; wi < words; ++wi) bits.next[wi * bits.stride] = bits.active[wi * bits.stride];
  const int wi = L.tally.worst_e / 32, bit = L.tally.worst_e % 32;
  const std::uint32_t act = bits.active[wi * bits.stride];
  bits.next[wi * bits.stride] = act ^ (1u << bit);
  L.tally.n_next = s.active + (((act >> bit) & 1u) ? -1 : 1);
  L.tally.next_hash = s.set_hash ^ v.set_key[L.tally.worst_e];
  L.tally.changes = 1;
}

// Ends pass `it` as solve_contact does (no contact, converged, boundary tie, cycle, single-
// change fallback). Returns whether the loop goes on, the sums then to be moved to the next set
// (or rebuilt over it, L.rebuild) by loop_update_rows over every row.
COXA_HD bool loop_update_begin(const PoseTablesView& v, const PoseBits& bits, PoseSums& s, PoseLoop& L) {
  if (L.single && L.tally.changes > 0) flip_worst_only(v, bits, s, L);
  if (L.tally.n_next == 0) {
    L.status = kPoseNoContact;
    L.running = false;
    return false;
  }
  if (L.tally.changes == 0) {
    L.converged = true;
    L.running = false;
    return false;
  }
  bool seen_next = false;
  for (int i = 0; i < L.n_seen; ++i) seen_next = seen_next || L.seen[i] == L.tally.next_hash;
  if (seen_next) {
    if (L.tally.worst <= kAmbiguousFraction * L.scale) {
      L.converged = true;
      L.running = false;
      L.ambiguous = L.tally.changes;
      return false;
    }
    if (L.single) {
      L.status = kPoseCycling;
      L.running = false;
      return false;
    }
    L.single = true;
    L.n_seen = 1;
    L.seen[0] = s.set_hash;
    flip_worst_only(v, bits, s, L);
  }
  // Moving the sums costs a row per change, rebuilding them a row per spring of the next set:
  // the cheaper is taken (a first pass typically drops most springs). Every backend makes the
  // same choice, so they add the same terms.
  L.rebuild = L.tally.changes > L.tally.n_next;
  if (L.rebuild) clear_sums(s);
  return true;
}

// Moves the sums of rows [e0, e1) of one group (moving or fixed; (hx, hy, hz) its head centre)
// from the current set to the next (the seed's subtract-K_e update), or with `rebuild` adds the
// next set's rows to cleared sums; densely over each word in row order so that a GPU warp's
// table reads are broadcasts.
template <int kPart = kAllSums>
COXA_HD void update_rows(const PoseTablesView& v, double hx, double hy, double hz, const PoseBits& bits,
                         bool rebuild, int e0, int e1, GroupSums& g, const double* w) {
  for (int wi = e0 / 32; wi * 32 < e1; ++wi) {
    const std::uint32_t nx = bits.next[wi * bits.stride];
    const std::uint32_t rows = rebuild ? nx : bits.active[wi * bits.stride] ^ nx;
    if (!rows) continue;
    const int b0 = wi * 32 > e0 ? wi * 32 : e0, b1 = wi * 32 + 32 < e1 ? wi * 32 + 32 : e1;
    for (int e = b0; e < b1; ++e) {
      const int bit = e & 31;
      if (!((rows >> bit) & 1u)) continue;
      const double we = w ? w[e] : weight_at(v, hx, hy, hz, e);
      add_row<true, kPart>(v, e, we, ((nx >> bit) & 1u) ? 1.0 : -1.0, g);
    }
  }
}
template <int kPart = kAllSums>
COXA_HD void group_update(const PoseTablesView& v, double hx, double hy, double hz, const PoseBits& bits,
                          bool rebuild, int e0, int e1, double* k, double* c, double* first, PoseSums& s,
                          const double* w) {
  GroupSums g;
  clear_group(g);
  update_rows<kPart>(v, hx, hy, hz, bits, rebuild, e0, e1, g, w);
  flush_group<kPart>(g, true, k, c, first, s);
}

// Whether a pass's update has anything to do in rows [e0, e1) (e0 a multiple of 32): a row whose
// sums it moves (a change; with `rebuild`, a spring of the next set) or an active word to set
// (a change, also where a rebuild adds nothing: springs that leave the set).
COXA_HD bool rows_to_move(const PoseBits& bits, bool rebuild, int e0, int e1) {
  std::uint32_t any = 0;
  for (int wi = e0 / 32; wi * 32 < e1; ++wi) {
    const std::uint32_t nx = bits.next[wi * bits.stride];
    any |= (bits.active[wi * bits.stride] ^ nx) | (rebuild ? nx : 0u);
  }
  return any != 0;
}

// The sums moved to the next set over rows [e0, e1) (e0 a multiple of 32), then the active
// words of those rows set to the next ones. A GPU block calls it once per shared-memory tile
// (with kStiffnessSums then kCheckSums for the two-walk variant: the second sets the words).
template <int kPart = kAllSums>
COXA_HD void loop_update_rows(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits, PoseSums& s,
                              bool rebuild, int e0, int e1, const double* w) {
  const int m_end = e1 < v.n_moving ? e1 : v.n_moving;
  if (e0 < m_end)
    group_update<kPart>(v, f.head_moving[0], f.head_moving[1], f.head_moving[2], bits, rebuild, e0, m_end, s.k_move,
                 s.c_move, s.first_move, s, w);
  const int f_begin = e0 > v.n_moving ? e0 : v.n_moving;
  if (f_begin < e1)
    group_update<kPart>(v, f.head_fixed[0], f.head_fixed[1], f.head_fixed[2], bits, rebuild, f_begin, e1, s.k_fix,
                 s.c_fix, s.first_fix, s, w);
  if (kPart != kStiffnessSums)  // (after the stiffness half, the check half follows over the same rows)
    for (int wi = e0 / 32; wi * 32 < e1; ++wi) bits.active[wi * bits.stride] = bits.next[wi * bits.stride];
}

// A walk over the table in row order, tile by tile, that keeps one group's local sums across
// the tiles and adds them to the pose's sums only when the group ends (at the first fixed row
// and at walk_end): the pose's sums are then not touched inside the tile loops (a GPU thread
// need not hold them beside the accumulators), and the additions are those of one walk over
// the whole table (pose_weights, loop_update), in the same order.
struct GroupWalk {
  GroupSums g;
  bool fixed;  // the walk has reached the fixed rows
};

COXA_HD void walk_begin(GroupWalk& w) {
  clear_group(w.g);
  w.fixed = false;
}

// Ends the moving group at the first fixed row.
COXA_HD void walk_reach(const PoseTablesView& v, GroupWalk& w, PoseSums& s, int e1) {
  if (w.fixed || e1 <= v.n_moving) return;
  flush_group(w.g, true, s.k_move, s.c_move, s.first_move, s);
  clear_group(w.g);
  w.fixed = true;
}

COXA_HD void walk_end(GroupWalk& w, PoseSums& s) {
  if (w.fixed)
    flush_group(w.g, true, s.k_fix, s.c_fix, s.first_fix, s);
  else
    flush_group(w.g, true, s.k_move, s.c_move, s.first_move, s);
}

// The weights pass over rows [e0, e1) of the walk (candidate bits, moments, both stiffness sums).
COXA_HD void walk_weights(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits, PoseSums& s,
                          GroupWalk& w, int e0, int e1) {
  const int nm = v.n_moving;
  if (e0 < nm) weights_rows<true>(v, f.head_moving, e0, e1 < nm ? e1 : nm, w.g, bits.candidate, bits.stride, nullptr);
  walk_reach(v, w, s, e1);
  if (e1 > nm) weights_rows<true>(v, f.head_fixed, e0 > nm ? e0 : nm, e1, w.g, bits.candidate, bits.stride, nullptr);
}

// A pass's move (or rebuild) of the sums over rows [e0, e1) of the walk, then those rows'
// active words set to the next ones.
COXA_HD void walk_update(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits, PoseSums& s,
                         bool rebuild, GroupWalk& w, int e0, int e1) {
  const int nm = v.n_moving;
  if (e0 < nm)
    update_rows(v, f.head_moving[0], f.head_moving[1], f.head_moving[2], bits, rebuild, e0, e1 < nm ? e1 : nm, w.g,
                nullptr);
  walk_reach(v, w, s, e1);
  if (e1 > nm)
    update_rows(v, f.head_fixed[0], f.head_fixed[1], f.head_fixed[2], bits, rebuild, e0 > nm ? e0 : nm, e1, w.g,
                nullptr);
  for (int wi = e0 / 32; wi * 32 < e1; ++wi) bits.active[wi * bits.stride] = bits.next[wi * bits.stride];
}

COXA_HD bool loop_update(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits, PoseSums& s,
                         PoseLoop& L, const double* w) {
  if (!loop_update_begin(v, bits, s, L)) return false;
  loop_update_rows(v, f, bits, s, L.rebuild, 0, v.n, w);
  return true;
}

COXA_HD void loop_end(const PoseTablesView& v, PoseLoop& L, PoseTotals& out) {
  out = PoseTotals{};
  out.iterations = L.it < v.max_iterations ? L.it : v.max_iterations;
  if (L.status == kPoseOk && !L.converged) L.status = kPoseNotConverged;
  out.status = L.status;
  out.ambiguous_springs = L.ambiguous;
  out.rescans = L.rescans;
  out.reverts = L.reverts;
}

// The pressures of the active springs over rows [e0, e1), into the loop's totals and `field`.
COXA_HD void loop_pressures(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits, PoseLoop& L,
                            int e0, int e1, const double* w, const double* delta, float* field) {
  const Disp6 u = disp_of(L.u), vm = disp_of(L.vm);  // registers, as in loop_scale
  const bool cached = delta && w;
  double peak = L.peak, weighted = L.weighted, contact = L.contact;
  const auto add = [&](int e, double d) {
    const double pr = v.kn_h * (w ? w[e] : triangle_weight(v, f, e)) * d;
    peak = max_of(peak, pr);
    weighted += pr * v.area_mm2[e];
    contact += v.area_mm2[e];
    if (field) field[v.model_index ? v.model_index[e] : e] = static_cast<float>(pr);
  };
  for (int wi = e0 / 32; wi * 32 < e1; ++wi) {
    const std::uint32_t act = bits.active[wi * bits.stride];
    if (!act) continue;
    const int b0 = wi * 32, b1 = b0 + 32 < e1 ? b0 + 32 : e1;
    if (cached) {
      for (int e = b0; e < b1; ++e)
        if ((act >> (e - b0)) & 1u) add(e, delta[e]);
    } else {
      word_strains(v, b0, b1, act, u, vm, add);  // dense, as in pass 1
    }
  }
  L.peak = peak;
  L.weighted = weighted;
  L.contact = contact;
}

COXA_HD void loop_totals(const PoseLoop& L, PoseTotals& out) {
  out.peak_pressure_mpa = L.peak;
  out.mean_pressure_mpa = L.contact > 0 ? L.weighted / L.contact : 0.0;
  out.contact_area_mm2 = L.contact;
}

// The whole iteration for one pose over the whole table: solve, prune, re-solve until the set
// is stable; fills the totals and (if `field` is set, zeroed by the caller) the pressure of
// every triangle, at field[model_index[e]]. w (if set) is the cache pose_weights filled;
// without it weights are recomputed where needed. delta (n doubles, with w) lets a CPU compute
// every strain once per pass in a dense loop the compiler vectorises; a GPU thread, short of
// memory, recomputes them instead (same numbers) and decides each pass in one scan
// (loop_scan), deciding it a second time only where a strain lies within the tolerance.
// tile_rows > 0 (a multiple of 32) walks each strain pass in tiles of that many rows and moves
// the sums in tiles of kWeightsTileRows, as the GPU's lockstep kernel does with its shared-
// memory tiles, so the CPU tests that order too.
COXA_HD void pose_iterate(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits,
                          PoseSums& s, const double* w, PoseTotals& out, float* field,
                          double* delta = nullptr, int tile_rows = 0) {
  const int step = tile_rows > 0 ? tile_rows : (v.n > 0 ? v.n : 1);
  PoseLoop L;
  loop_begin(v, f, s, true, L);
  const bool cached = delta && w;
  while (L.running && loop_solve(v, f, s, L)) {
    if (cached) {
      loop_scale(v, bits, L, 0, v.n, w, delta);
      loop_decide_begin(v, s, L);
      loop_decide(v, bits, L, 0, v.n, w, delta);
    } else {
      loop_scan_begin(v, s, L);
      for (int e0 = 0; e0 < v.n; e0 += step) loop_scan(v, bits, L, e0, e0 + step < v.n ? e0 + step : v.n);
      if (!loop_scan_finish(v, bits, L)) {
        loop_decide_begin(v, s, L);
        for (int e0 = 0; e0 < v.n; e0 += step)
          loop_decide(v, bits, L, e0, e0 + step < v.n ? e0 + step : v.n, nullptr, nullptr);
      }
    }
    if (tile_rows > 0) {
      if (loop_update_begin(v, bits, s, L))
        for (int e0 = 0; e0 < v.n; e0 += kWeightsTileRows)
          loop_update_rows(v, f, bits, s, L.rebuild, e0, e0 + kWeightsTileRows < v.n ? e0 + kWeightsTileRows : v.n, w);
    } else {
      loop_update(v, f, bits, s, L, w);
    }
  }
  loop_end(v, L, out);
  if (out.status != kPoseOk) return;
  for (int e0 = 0; e0 < v.n; e0 += step)
    loop_pressures(v, f, bits, L, e0, e0 + step < v.n ? e0 + step : v.n, w, cached ? delta : nullptr, field);
  loop_totals(L, out);
}

}  // namespace coxa::detail
