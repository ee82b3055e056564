// The per-pose sweep's active-set iteration (pose_solve.hpp says what the whole is): the loop
// state, its steps (solve, scan or scale and decide, update, pressures) and pose_iterate, which
// runs them for one pose. Host and device code (COXA_HD).
#pragma once
#include <cmath>
#include <cstdint>

#include "pose/cholesky.hpp"
#include "pose/pose_sums.hpp"
#include "pose/pose_tables.hpp"
#include "pose/zero_mode_check.hpp"

namespace coxa::detail {

// Active sets remembered for cycle detection (cycles longer than this end as not_converged).
inline constexpr int kPoseHistory = 128;
// A cycle whose flips are all this small relative to the largest |delta| is a boundary tie:
// the current set is accepted, its flipping springs counted ambiguous (the one home of this
// rule: solve_contact, both sweep backends and the test oracle read it here).
inline constexpr double kAmbiguousFraction = 1e-3;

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
  int n_seen, it;
  SolveStatus status;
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
  GapHeads heads;     // the pose's head centres, for the articular gap of a row (row_gap)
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
  L.status = live && s.active == 0 ? SolveStatus::no_springs : SolveStatus::ok;
  L.running = live && s.active > 0;
  for (int i = 0; i < 6; ++i) L.u[i] = L.vm[i] = 0.0;
  L.peak = L.weighted = L.contact = 0.0;
  for (int i = 0; i < 3; ++i) {
    L.heads.m[i] = f.head_moving[i];
    L.heads.f[i] = f.head_fixed[i];
  }
}

// The zero-stiffness ratio (zero_mode_check.hpp) of the current set's check springs at this
// pose, which loop_system compares with v.zero_mode_ratio.
COXA_HD double pose_zero_mode_ratio(const PoseTablesView& v, const PoseFrame& f, const PoseSums& s) {
  const double* r = f.r;
  double full[36];
  rotated_sum(s.c_move, s.c_fix, r, full);
  double first[3];
  for (int i = 0; i < 3; ++i)
    first[i] = r[i * 3 + 0] * s.first_move[0] + r[i * 3 + 1] * s.first_move[1] +
               r[i * 3 + 2] * s.first_move[2] + s.first_fix[i];
  return zero_mode_ratio(full, s.area, first, s.second, v.ndof == 6);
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
  const int nd = v.ndof;
  if (pose_zero_mode_ratio(v, f, s) < v.zero_mode_ratio) {
    L.status = SolveStatus::zero_stiffness_mode;
    L.running = false;
    return false;
  }
  double full[36];
  rotated_sum(s.k_move, s.k_fix, f.r, full);
  for (int i = 0; i < nd; ++i)
    for (int j = 0; j < nd; ++j) a[i * nd + j] = full[i * 6 + j];
  for (int i = 0; i < nd; ++i) b[i] = L.load[i];
  if (v.cartilage_mm) {
    // The articular gap's load: T gap_move + gap_fix (T = blockdiag(R, R), as the stiffness).
    const double* r = f.r;
    for (int i = 0; i < nd; ++i) {
      const int bi = i / 3 * 3, ri = i % 3;
      b[i] += r[ri * 3 + 0] * s.gap_move[bi + 0] + r[ri * 3 + 1] * s.gap_move[bi + 1] +
              r[ri * 3 + 2] * s.gap_move[bi + 2] + s.gap_fix[i];
    }
  }
  return true;
}

// The system of the pass could not be factored: the stiffness is not positive definite.
COXA_HD void loop_singular(PoseLoop& L) {
  L.status = SolveStatus::singular;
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
  if (delta && w && v.cartilage_mm) {
    // The articular gap: delta_n - g (row_strain, the one rule), one row at a time.
    for (int e = e0; e < e1; ++e) {
      const double d = row_strain(v, e, u, vm, L.heads);
      delta[e] = d;
      scale = max_of(scale, w[e] > 0.0 ? fabs(d) : 0.0);
    }
  } else if (delta && w) {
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
      word_strains(v, b0, b1, c, u, vm, L.heads, [&](int, double d) { scale = max_of(scale, fabs(d)); });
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
                         const Disp6& vm, const GapHeads& h, const double* delta) {
  const int b0 = wi * 32;
  const std::uint32_t nx = (above | (act & holds)) & c;
  std::uint32_t diff = nx ^ act;
  while (diff) {
    const int e = b0 + lowest_bit(diff);
    diff &= diff - 1;
    const double d = delta ? delta[e] : row_strain(v, e, u, vm, h);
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
      word_strains(v, b0, b1, c, u, vm, L.heads, mark);
    decide_word<false>(v, bits, t, wi, c, bits.active[wi * bits.stride], above, holds, u, vm, L.heads,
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
    word_strains(v, b0, b1, c, u, vm, L.heads, [&](int e, double d) {
      const double a = fabs(d);
      scale = max_of(scale, a);
      min_abs = a < min_abs ? a : min_abs;  // a NaN strain is decided alike by both rules
      above |= static_cast<std::uint32_t>(d > 0.0) << (e - b0);
      holds |= static_cast<std::uint32_t>(d >= 0.0) << (e - b0);
    });
    decide_word<true>(v, bits, t, wi, c, bits.active[wi * bits.stride], above, holds, u, vm, L.heads, nullptr);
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

// Ends pass `it`: no contact, converged, boundary tie, cycle, single-change fallback - the
// pruning rule of every solve (solve_contact and both sweep backends run this code, so a change
// to the rule is made here). Returns whether the loop goes on, the sums then to be moved to the
// next set (or rebuilt over it, L.rebuild) by loop_update_rows over every row.
COXA_HD bool loop_update_begin(const PoseTablesView& v, const PoseBits& bits, PoseSums& s, PoseLoop& L) {
  if (L.single && L.tally.changes > 0) flip_worst_only(v, bits, s, L);
  if (L.tally.n_next == 0) {
    L.status = SolveStatus::no_contact;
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
      L.status = SolveStatus::cycling;
      L.running = false;
      return false;
    }
    L.single = true;
    L.n_seen = 1;
    L.seen[0] = s.set_hash;
    flip_worst_only(v, bits, s, L);
  }
  // Moving the sums costs a row per change, rebuilding them a row per spring of the next set:
  // the sweep takes the cheaper (a first pass typically drops most springs), every backend
  // alike, so they add the same terms; solve_contact may ask for one way (solver.update).
  L.rebuild = v.sums_update == kSumsCheaper ? L.tally.changes > L.tally.n_next : v.sums_update == kSumsRebuild;
  if (L.rebuild) clear_sums(s);
  return true;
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
  if (L.status == SolveStatus::ok && !L.converged) L.status = SolveStatus::not_converged;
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
    const double pr = v.kn_h * (w ? w[e] : candidate_weight(v, f, e)) * d;  // e is active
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
      word_strains(v, b0, b1, act, u, vm, L.heads, add);  // dense, as in pass 1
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

// What pose_iterate tells a caller that needs more of a solve than the totals (solve_contact:
// the zero-mode ratio of the last pass, the springs brought back, the displacement). The
// default does nothing and compiles away, so the sweep's passes do no extra work.
struct NoPoseTrace {
  // Pass L.it has begun over the set the sums s hold: its zero-mode check was made (and the
  // system solved, unless L.running is now false) when L.it <= v.max_iterations.
  COXA_HD void pass_begun(const PoseTablesView&, const PoseFrame&, const PoseSums&, const PoseLoop&) {}
  // Pass L.it goes on: the sums are about to move from bits.active to bits.next.
  COXA_HD void moving(const PoseTablesView&, const PoseBits&, const PoseLoop&) {}
  // The loop has ended (L.status; L.u the last solution when it is ok).
  COXA_HD void ended(const PoseLoop&) {}
};

// The whole iteration for one pose over the whole table: solve, prune, re-solve until the set
// is stable; fills the totals and (if `field` is set, zeroed by the caller) the pressure of
// every triangle, at field[model_index[e]]. w (if set) is the cache pose_weights filled;
// without it weights are recomputed where needed. delta (n doubles, with w) lets a CPU compute
// every strain once per pass in a dense loop the compiler vectorises; a GPU thread, short of
// memory, recomputes them instead (same numbers) and decides each pass in one scan
// (loop_scan), deciding it a second time only where a strain lies within the tolerance.
// tile_rows > 0 (a multiple of 32) walks each strain pass in tiles of that many rows and moves
// the sums in tiles of kWeightsTileRows, as the GPU's lockstep kernel does with its shared-
// memory tiles, so the CPU tests that order too. On return bits.active holds the final set
// (and s its sums) when the status is ok.
template <class Trace = NoPoseTrace>
COXA_HD void pose_iterate(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits,
                          PoseSums& s, const double* w, PoseTotals& out, float* field,
                          double* delta = nullptr, int tile_rows = 0, Trace&& trace = Trace{}) {
  const int step = tile_rows > 0 ? tile_rows : (v.n > 0 ? v.n : 1);
  PoseLoop L;
  loop_begin(v, f, s, true, L);
  const bool cached = delta && w;
  while (L.running) {
    const bool solved = loop_solve(v, f, s, L);
    trace.pass_begun(v, f, s, L);
    if (!solved) break;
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
    if (!loop_update_begin(v, bits, s, L)) continue;  // the loop has stopped
    trace.moving(v, bits, L);
    if (tile_rows > 0) {
      for (int e0 = 0; e0 < v.n; e0 += kWeightsTileRows)
        loop_update_rows(v, f, bits, s, L.rebuild, e0, e0 + kWeightsTileRows < v.n ? e0 + kWeightsTileRows : v.n, w);
    } else {
      loop_update_rows(v, f, bits, s, L.rebuild, 0, v.n, w);
    }
  }
  loop_end(v, L, out);
  trace.ended(L);
  if (out.status != SolveStatus::ok) return;
  for (int e0 = 0; e0 < v.n; e0 += step)
    loop_pressures(v, f, bits, L, e0, e0 + step < v.n ? e0 + step : v.n, w, cached ? delta : nullptr, field);
  loop_totals(L, out);
}

}  // namespace coxa::detail
