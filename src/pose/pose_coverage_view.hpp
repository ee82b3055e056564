// Coverage per fragment pose from PoseCoverage's two spherical depth maps (the method:
// include/coxa/pose_coverage.hpp), written once for host and device (COXA_HD): PoseCoverage::at
// runs these functions on the host, the coverage kernel (kernels/coverage_device.cu) on the
// GPU, one warp or one thread per pose (kCoveragePolicies), over the same data by pointer (PoseCoverageView, host or device
// pointers). The pose is the rotation (row-major 3x3) and translation the pose kernels receive
// (pose_transform, kernels/sweep_device.hpp kPoseDoubles).
#pragma once
#include <cmath>
#include <cstdint>

#include "pose/coverage_scan.hpp"
#include "pose/hd.hpp"
#include "pose/vec3.hpp"

namespace coxa::detail {

// PoseCoverage's data, by pointer (its maps, the area grid's fixed depths, the area grid).
struct PoseCoverageView {
  const float* fixed = nullptr;       // n_theta x n_phi, row theta; -1 where none found
  const float* fragment = nullptr;    // the same for the fragment (unmoved)
  const float* grid_fixed = nullptr;  // the fixed depth along each area-grid direction
  // Per area-grid cell, the rotation (degrees) a pose needs before the cell's direction can look
  // up a fragment depth (src/osteotomy/fragment_clearance.hpp); nullptr: no cell is skipped.
  const float* grid_clearance_deg = nullptr;
  CoverageGridView grid;
  std::int64_t n_theta = 0, n_phi = 0;
  double inv_bin_rad = 0;
  double head_radius_mm = 0, max_gap_mm = 0, shell_radius_mm = 0;
  Vec3 cut_center_mm{0, 0, 0};  // relative to the head centre
  // The rim calibration PoseCoverage::at adds (0 for the area measures).
  double lce_offset_deg = 0, ace_offset_deg = 0, acetabular_index_offset_deg = 0,
         extrusion_index_offset_pct = 0, acetabular_version_offset_deg = 0;
};

// atan2 to about 1e-5 rad (a minimax polynomial on [0, 1]): the map lookups need only the
// bin, and atan2 twice per direction would dominate the cost of a pose.
COXA_HD double coverage_fast_atan2(double y, double x) {
  const double ax = fabs(x), ay = fabs(y);
  const double hi = ax < ay ? ay : ax, lo = ay < ax ? ay : ax;  // std::max / std::min
  if (hi == 0.0) return 0.0;
  const double a = lo / hi, s = a * a;
  double r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) r = 0.5 * 3.14159265358979323846 - r;
  if (x < 0) r = 3.14159265358979323846 - r;
  return y < 0 ? -r : r;
}

// The map bin of a direction (need not be unit). Rounded by truncation of non-negative values:
// lround is a library call, and this runs once or twice per direction per pose.
COXA_HD std::int64_t coverage_bin(const PoseCoverageView& v, Vec3 d) {
  const double theta = coverage_fast_atan2(sqrt(d.x * d.x + d.y * d.y), d.z);  // [0, pi]
  const double phi = coverage_fast_atan2(d.y, d.x);                            // [-pi, pi]
  std::int64_t it = static_cast<std::int64_t>(theta * v.inv_bin_rad + 0.5);
  if (it > v.n_theta - 1) it = v.n_theta - 1;
  std::int64_t ip = static_cast<std::int64_t>(phi * v.inv_bin_rad + static_cast<double>(v.n_phi) + 0.5);
  if (ip >= v.n_phi) ip -= v.n_phi;
  if (ip >= v.n_phi) ip -= v.n_phi;  // phi = pi exactly
  return it * v.n_phi + ip;
}

// The depth of the posed pelvis from the fixed and moved fragment depths: the nearer bone.
COXA_HD double coverage_nearer(double fixed, double fragment) {
  double best = fixed > 0 ? fixed : -1.0;
  if (fragment > 0 && (best < 0 || fragment < best)) best = fragment;
  return best;
}

// A pose's map-back: q = R^T p + c for a moved point p (relative to the head centre).
struct CoverageMove {
  double rt[9];     // R^T, row-major
  Vec3 c;           // o - R^T (o + t), o the cut centre relative to the head centre
  bool exact;       // c ~ 0: the map-back keeps the ray through the head centre
  int steps;        // radius corrections on the shell
  double reach_deg; // the farthest any direction's first fragment lookup lands from it
};

COXA_HD Vec3 coverage_rotate(const double* m, Vec3 d) {
  return {m[0] * d.x + m[1] * d.y + m[2] * d.z, m[3] * d.x + m[4] * d.y + m[5] * d.z,
          m[6] * d.x + m[7] * d.y + m[8] * d.z};
}
COXA_HD double coverage_norm(Vec3 d) { return sqrt(d.x * d.x + d.y * d.y + d.z * d.z); }

// r9: the pose's rotation R (row-major), t3: its translation (mm), as pose_transform gives them.
COXA_HD CoverageMove coverage_move(const PoseCoverageView& v, const double* r9, const double* t3) {
  CoverageMove m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.rt[i * 3 + j] = r9[j * 3 + i];
  const Vec3 o = v.cut_center_mm;
  m.c = o - coverage_rotate(m.rt, o + Vec3{t3[0], t3[1], t3[2]});
  const double off = coverage_norm(m.c);
  m.exact = off < 1e-9;
  // A second radius correction once the mapped-back line passes over 1 mm from the centre.
  m.steps = off > 1.0 ? 2 : 1;
  // The reach: R^T turns a direction by at most R's angle (from its trace), and the first
  // lookup's shell point r0 R^T d + c lies within asin(|c| / r0) of R^T d (any angle once
  // |c| >= r0). Only the first lookup matters: where it finds no fragment the depth is the
  // fixed pelvis's (coverage_depth).
  const double cos_angle = 0.5 * (m.rt[0] + m.rt[4] + m.rt[8] - 1.0);
  const double angle = acos(cos_angle > 1.0 ? 1.0 : (cos_angle < -1.0 ? -1.0 : cos_angle));
  const double r0 = v.shell_radius_mm;
  m.reach_deg = off < r0 ? cov_rad_to_deg(angle + asin(off / r0)) : 360.0;
  return m;
}

// The posed pelvis's depth along hip-frame unit direction d, given the fixed depth there.
COXA_HD double coverage_depth(const PoseCoverageView& v, const CoverageMove& m, Vec3 d, double fixed) {
  double moved_depth = -1.0;
  const Vec3 u = coverage_rotate(m.rt, d);
  if (m.exact) {
    moved_depth = v.fragment[coverage_bin(v, u)];
  } else {
    // Fixed point of |q(r)| = D(q(r)/|q(r)|) along the mapped-back line q(r) = r R^T d + c.
    double r = v.shell_radius_mm;
    for (int s = 0; s < m.steps; ++s) {
      const Vec3 q = r * u + m.c;
      const double dq = v.fragment[coverage_bin(v, q)];
      if (dq < 0) {
        r = -1.0;
        break;
      }
      r += dq - coverage_norm(q);
    }
    moved_depth = r > 0 ? r : -1.0;
  }
  return coverage_nearer(fixed, moved_depth);
}

COXA_HD double coverage_depth(const PoseCoverageView& v, const CoverageMove& m, Vec3 d) {
  return coverage_depth(v, m, d, v.fixed[coverage_bin(v, d)]);
}

// The pose's label measures (no calibration): measure_coverage's definitions over the depth.
// Lanes: SerialLanes (one thread evaluates every direction) or the per-warp kernel's lanes
// (coverage_scan.hpp); both give the same measures to the bit.
template <typename Lanes>
COXA_HD CoverageValues pose_label_coverage(const PoseCoverageView& v, const double* r9, const double* t3,
                                           const Lanes& lanes) {
  const CoverageMove m = coverage_move(v, r9, t3);
  const auto test = [&](double r) { return covers_head(r, v.head_radius_mm, v.max_gap_mm) ? r : -1.0; };
  const auto covered = [&](Vec3 d) { return test(coverage_depth(v, m, d)); };
  CoverageValues c;
  rim_measures(lanes, covered, v.head_radius_mm, c);
  const CoverageGridView& g = v.grid;
  area_measures(
      lanes, g,
      [&](std::int64_t e) {
        // A cell beyond the pose's reach finds no fragment: its depth is the fixed pelvis's,
        // what coverage_depth returns there, without the fragment lookups (most of a pose's
        // cost: the area grid is 32,400 cells).
        if (v.grid_clearance_deg && v.grid_clearance_deg[e] > m.reach_deg)
          return test(coverage_nearer(v.grid_fixed[e], -1.0));
        const Vec3 d{g.dirs[3 * e], g.dirs[3 * e + 1], g.dirs[3 * e + 2]};
        return test(coverage_depth(v, m, d, v.grid_fixed[e]));
      },
      c);
  return c;
}

COXA_HD CoverageValues pose_label_coverage(const PoseCoverageView& v, const double* r9, const double* t3) {
  return pose_label_coverage(v, r9, t3, SerialLanes{});
}

// The pose's coverage as PoseCoverage::at reports it: the label measures, rim-calibrated.
template <typename Lanes>
COXA_HD CoverageValues pose_coverage(const PoseCoverageView& v, const double* r9, const double* t3,
                                     const Lanes& lanes) {
  CoverageValues c = pose_label_coverage(v, r9, t3, lanes);
  c.lce_deg += v.lce_offset_deg;
  c.ace_deg += v.ace_offset_deg;
  c.acetabular_index_deg += v.acetabular_index_offset_deg;
  c.extrusion_index_pct += v.extrusion_index_offset_pct;
  c.acetabular_version_deg += v.acetabular_version_offset_deg;
  return c;
}

COXA_HD CoverageValues pose_coverage(const PoseCoverageView& v, const double* r9, const double* t3) {
  return pose_coverage(v, r9, t3, SerialLanes{});
}

}  // namespace coxa::detail
