// The per-pose physics of the sweep, written once for host and device (COXA_HD): the CPU
// backend calls it in a loop over poses on its threads, the CUDA backend calls it with one
// GPU thread per pose. Formulation: docs/sweep-math.md. For a pose (R, t) about
// the rotation centre o:
//   w_e = 1 / h_e(pose) for springs that still face femoral cartilage, else 0
//   K   = T [sum_moving w_e Khat_e] T^T + sum_fixed w_e Khat_e,   T = blockdiag(R, R)
//   delta_n,e = b_e . V,  V = T^T U (moving) or U (fixed),  p_e = kn h_e0-free: kn_h w_e delta_e
// and the active set is pruned by one rule (pose_loop.hpp: the tolerance, the single-change
// fallback on a cycle, the ambiguity rule and the statuses), which solve_contact runs too over
// the unmoved model's tables, so every backend and the single analysis agree pose by pose.
//
// Memory per pose is two or three bits per triangle (candidate, active, next): delta_e and w_e
// are recomputed from the triangle tables when needed instead of stored, which is what lets a
// GPU run a million poses at once. Cycle detection keeps 64-bit Zobrist hashes of the active
// sets seen (a random key per triangle, XOR-ed), not the sets; two different sets share a hash
// with probability 2^-64 per comparison.
//
// The code is in three headers: pose_tables.hpp (tables, frame, weights, strains, bit sets),
// pose_sums.hpp (the stiffness sums, the weights pass, the move between sets) and pose_loop.hpp
// (the active-set iteration and pose_iterate).
#pragma once
#include "pose/pose_loop.hpp"
#include "pose/pose_sums.hpp"
#include "pose/pose_tables.hpp"
