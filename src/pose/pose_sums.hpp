// The per-pose sweep's stiffness sums (pose_solve.hpp says what the whole is): the packed
// sums of a pose, the local accumulators of a walk over rows, the weights-and-assembly pass and
// the move of the sums from one active set to the next. Host and device code (COXA_HD).
#pragma once
#include <cstdint>

#include "pose/packed_sym6.hpp"
#include "pose/pose_tables.hpp"

namespace coxa::detail {

// The packed sums a pose's stiffness is built from (unrotated frame), and the area moments of
// the active check springs (moving ones unrotated, rotated when used).
struct PoseSums {
  double k_move[21], k_fix[21], c_move[21], c_fix[21];
  double area, first_move[3], first_fix[3], second;
  // The articular gap's load sum_e k_n,e g_e A_e b_e over the set (moving ones unrotated; zero
  // unless v.cartilage_mm): K_A U = F + that (docs/physics.md, "The initial articular gap").
  double gap_move[6], gap_fix[6];
  int active;               // springs in the set
  std::uint64_t set_hash;   // XOR of set_key over the set
};

COXA_HD void clear_sums(PoseSums& s) {
  for (int i = 0; i < 21; ++i) s.k_move[i] = s.k_fix[i] = s.c_move[i] = s.c_fix[i] = 0.0;
  s.area = s.second = 0.0;
  for (int i = 0; i < 3; ++i) s.first_move[i] = s.first_fix[i] = 0.0;
  for (int i = 0; i < 6; ++i) s.gap_move[i] = s.gap_fix[i] = 0.0;
  s.active = 0;
  s.set_hash = 0;
}

// A group's additions to the sums over a range of rows, accumulated locally (registers on a
// GPU; the compiler need not assume they alias the tables) and added to the sums at the end.
struct GroupSums {
  double k[21], c[21];
  double area, f0, f1, f2, second;
  double gap[6];  // the articular gap's load (PoseSums::gap_move)
  int count;
  std::uint64_t hash;
};

COXA_HD void clear_group(GroupSums& g) {
  for (int i = 0; i < 21; ++i) g.k[i] = g.c[i] = 0.0;
  g.area = g.f0 = g.f1 = g.f2 = g.second = 0.0;
  for (int i = 0; i < 6; ++i) g.gap[i] = 0.0;
  g.count = 0;
  g.hash = 0;
}

// Adds (sign = +1) or removes (-1) row e with spring weight w: sign * w * (Khat_e, Kcheck_e)
// when kAssemble, and the area moments and set membership; with the articular gap (gap = the
// row's g at the pose) its load sign * kn_h w A g b_e too, assembled or not (the batched CPU
// path and the tensor-core weights take K from a matrix product, the rest from here).
template <bool kAssemble>
COXA_HD void add_row(const PoseTablesView& v, int e, double w, double sign, GroupSums& g, double gap) {
  if (kAssemble) {
    const double sw = sign * w;
    const double* kh = v.k_hat + e * v.k_row_stride;
    const double* kc = v.k_check + e * v.k_row_stride;
    for (int i = 0; i < 21; ++i) {
      g.k[i] += sw * kh[i];
      g.c[i] += sw * kc[i];
    }
  }
  const double a = sign * v.area_mm2[e];
  g.area += a;
  g.f0 += a * v.cx[e];
  g.f1 += a * v.cy[e];
  g.f2 += a * v.cz[e];
  g.second += a * (v.cx[e] * v.cx[e] + v.cy[e] * v.cy[e] + v.cz[e] * v.cz[e]);
  g.count += sign > 0 ? 1 : -1;
  g.hash ^= v.set_key[e];
  if (v.cartilage_mm) {
    const double f = sign * v.kn_h * w * v.area_mm2[e] * gap;
    const double* b = v.b_normal + static_cast<long long>(e) * 6;
    for (int i = 0; i < 6; ++i) g.gap[i] += f * b[i];
  }
}
// The gap add_row is given: the row's at the pose (hc its group's head centre), 0 when closed.
COXA_HD double add_row_gap(const PoseTablesView& v, double hx, double hy, double hz, int e) {
  return v.cartilage_mm ? row_gap_at(v, hx, hy, hz, e) : 0.0;
}

COXA_HD void flush_group(const GroupSums& g, bool assembled, double* k, double* c, double* first, double* gap,
                         PoseSums& s) {
  if (assembled)
    for (int i = 0; i < 21; ++i) {
      k[i] += g.k[i];
      c[i] += g.c[i];
    }
  s.area += g.area;
  first[0] += g.f0;
  first[1] += g.f1;
  first[2] += g.f2;
  s.second += g.second;
  for (int i = 0; i < 6; ++i) gap[i] += g.gap[i];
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

// Weights of triangles [e0, e1) of one group (all moving or all fixed; hc = the head centre
// in that group's frame). Accumulates into local copies (so the compiler need not assume the
// sums alias the tables) and ORs the candidate bits into their words.
template <bool kAssemble>
COXA_HD void weights_rows(const PoseTablesView& v, const double* hc, int e0, int e1, GroupSums& g,
                          std::uint32_t* candidate, long long stride, double* w_out) {
  std::uint32_t word = 0;
  for (int e = e0; e < e1; ++e) {
    const double w = weight_from(v, hc, e);
    if (w_out) w_out[e] = w;
    if (w > 0.0) {
      word |= 1u << (e & 31);
      add_row<kAssemble>(v, e, w, 1.0, g, add_row_gap(v, hc[0], hc[1], hc[2], e));
    }
    if ((e & 31) == 31 || e + 1 == e1) {
      candidate[(e >> 5) * stride] |= word;
      word = 0;
    }
  }
}
template <bool kAssemble>
COXA_HD void group_weights(const PoseTablesView& v, const double* hc, int e0, int e1,
                           double* k, double* c, double* first, double* gap, PoseSums& s,
                           std::uint32_t* candidate, long long stride, double* w_out) {
  GroupSums g;
  clear_group(g);
  weights_rows<kAssemble>(v, hc, e0, e1, g, candidate, stride, w_out);
  flush_group(g, kAssemble, k, c, first, gap, s);
}

// Weights (and, with kAssemble, the stiffness sums) of rows [e0, e1), each group against the
// head centre in its own frame. A GPU block calls it once per shared-memory tile with a view
// that points into the tile; pose_weights calls it once for the whole table.
template <bool kAssemble>
COXA_HD void weights_over(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits,
                          PoseSums& s, int e0, int e1, double* w_out) {
  const int m_end = e1 < v.n_moving ? e1 : v.n_moving;
  if (e0 < m_end)
    group_weights<kAssemble>(v, f.head_moving, e0, m_end, s.k_move, s.c_move, s.first_move, s.gap_move, s,
                                    bits.candidate, bits.stride, w_out);
  const int f_begin = e0 > v.n_moving ? e0 : v.n_moving;
  if (f_begin < e1)
    group_weights<kAssemble>(v, f.head_fixed, f_begin, e1, s.k_fix, s.c_fix, s.first_fix, s.gap_fix, s,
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

// pose_weights for weights given instead of measured at the pose (w_e > 0: a candidate, and
// every candidate starts active): solve_contact's unmoved model, where every triangle is a
// spring whatever its gap. The same additions in the same order as pose_weights. f: the pose
// (the articular gap's head centres).
COXA_HD void pose_sums_of_weights(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits,
                                  const double* w, PoseSums& s) {
  clear_sums(s);
  clear_candidates(v, bits);
  const auto group = [&](int e0, int e1, const double* hc, double* k, double* c, double* first, double* gap) {
    GroupSums g;
    clear_group(g);
    for (int e = e0; e < e1; ++e)
      if (w[e] > 0.0) {
        bits.candidate[(e >> 5) * bits.stride] |= 1u << (e & 31);
        add_row<true>(v, e, w[e], 1.0, g, add_row_gap(v, hc[0], hc[1], hc[2], e));
      }
    flush_group(g, true, k, c, first, gap, s);
  };
  group(0, v.n_moving, f.head_moving, s.k_move, s.c_move, s.first_move, s.gap_move);
  group(v.n_moving, v.n, f.head_fixed, s.k_fix, s.c_fix, s.first_fix, s.gap_fix);
  activate_candidates(v, bits);
}

// The rows of [e0, e1) of one group (moving or fixed; (hx, hy, hz) its head centre) whose sums a
// pass moves from the current set to the next: fn(e, w_e, sign, g_e) for each, in row order -
// sign +1 for a spring that joins, -1 for one that leaves; with `rebuild`, +1 for every spring of
// the next set; g_e the articular gap (add_row_gap). update_rows adds them to a walk's sums.
template <class Fn>
COXA_HD void for_each_moved_row(const PoseTablesView& v, double hx, double hy, double hz, const PoseBits& bits,
                                bool rebuild, int e0, int e1, const double* w, Fn&& fn) {
  for (int wi = e0 / 32; wi * 32 < e1; ++wi) {
    const std::uint32_t nx = bits.next[wi * bits.stride];
    const std::uint32_t rows = rebuild ? nx : bits.active[wi * bits.stride] ^ nx;
    if (!rows) continue;
    const int b0 = wi * 32 > e0 ? wi * 32 : e0, b1 = wi * 32 + 32 < e1 ? wi * 32 + 32 : e1;
    for (int e = b0; e < b1; ++e) {
      const int bit = e & 31;
      if (!((rows >> bit) & 1u)) continue;
      const double we = w ? w[e] : candidate_weight_at(v, hx, hy, hz, e);  // next or active: a candidate
      fn(e, we, ((nx >> bit) & 1u) ? 1.0 : -1.0, add_row_gap(v, hx, hy, hz, e));
    }
  }
}

// Moves the sums of rows [e0, e1) of one group from the current set to the next (the seed's
// subtract-K_e update), or with `rebuild` adds the next set's rows to cleared sums; densely
// over each word in row order so that a GPU warp's table reads are broadcasts.
COXA_HD void update_rows(const PoseTablesView& v, double hx, double hy, double hz, const PoseBits& bits,
                         bool rebuild, int e0, int e1, GroupSums& g, const double* w) {
  for_each_moved_row(v, hx, hy, hz, bits, rebuild, e0, e1, w,
                     [&](int e, double we, double sign, double gap) { add_row<true>(v, e, we, sign, g, gap); });
}
COXA_HD void group_update(const PoseTablesView& v, double hx, double hy, double hz, const PoseBits& bits,
                          bool rebuild, int e0, int e1, double* k, double* c, double* first, double* gap,
                          PoseSums& s, const double* w) {
  GroupSums g;
  clear_group(g);
  update_rows(v, hx, hy, hz, bits, rebuild, e0, e1, g, w);
  flush_group(g, true, k, c, first, gap, s);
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
// words of those rows set to the next ones. A GPU block calls it once per shared-memory tile.
COXA_HD void loop_update_rows(const PoseTablesView& v, const PoseFrame& f, const PoseBits& bits, PoseSums& s,
                              bool rebuild, int e0, int e1, const double* w) {
  const int m_end = e1 < v.n_moving ? e1 : v.n_moving;
  if (e0 < m_end)
    group_update(v, f.head_moving[0], f.head_moving[1], f.head_moving[2], bits, rebuild, e0, m_end, s.k_move,
                 s.c_move, s.first_move, s.gap_move, s, w);
  const int f_begin = e0 > v.n_moving ? e0 : v.n_moving;
  if (f_begin < e1)
    group_update(v, f.head_fixed[0], f.head_fixed[1], f.head_fixed[2], bits, rebuild, f_begin, e1, s.k_fix,
                 s.c_fix, s.first_fix, s.gap_fix, s, w);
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
  flush_group(w.g, true, s.k_move, s.c_move, s.first_move, s.gap_move, s);
  clear_group(w.g);
  w.fixed = true;
}

COXA_HD void walk_end(GroupWalk& w, PoseSums& s) {
  if (w.fixed)
    flush_group(w.g, true, s.k_fix, s.c_fix, s.first_fix, s.gap_fix, s);
  else
    flush_group(w.g, true, s.k_move, s.c_move, s.first_move, s.gap_move, s);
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

}  // namespace coxa::detail
