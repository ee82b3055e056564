// The coverage measures (definitions: coxa/coverage.hpp, docs/physics.md "Coverage measures")
// over a `covered` test, written once for host and device (COXA_HD, plain doubles, no Eigen):
// measure_coverage (src/geometry/coverage.cpp, any depth function), PoseCoverage::at
// (src/osteotomy/pose_coverage.cpp, the host) and the coverage kernel (kernels/coverage_device.cu)
// all run these functions, so they evaluate the same directions in the same order with the same
// arithmetic. `covered(Vec3 direction)` returns the acetabular depth (mm) where the acetabulum
// covers the head along the hip-frame unit direction, else a negative value.
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>

#include "coxa/covers_head.hpp"
#include "pose/hd.hpp"
#include "pose/vec3.hpp"

namespace coxa::detail {

inline constexpr double centre_edge_step_deg = 0.25;
// A gap in the coverage narrower than this is a hole in the labels (a ray lost to label
// roughness, a perforated plate on a coarse scan), not the rim: the scan goes on past it.
inline constexpr double centre_edge_hole_deg = 5.0;

// coxa::deg_to_rad's constant (coxa/units.hpp, whose <numbers> the C++17 kernels cannot
// include); pose_coverage.cpp static_asserts that the two are the same double.
inline constexpr double coverage_deg_per_rad = 180.0 / 3.14159265358979323846;
COXA_HD double cov_deg_to_rad(double deg) { return deg / coverage_deg_per_rad; }
COXA_HD double cov_rad_to_deg(double rad) { return rad * coverage_deg_per_rad; }

// The measures as plain doubles (the order and meaning of coxa::Coverage's fields), what the
// device returns per pose.
struct CoverageValues {
  double lce_deg, ace_deg, acetabular_index_deg, head_coverage_pct, extrusion_index_pct,
      anterior_wall_pct, posterior_wall_pct, acetabular_version_deg;
};

// The area grid of the coverage percentages (built by coverage_grid(), src/geometry/coverage.cpp):
// its directions (x, y, z interleaved) and per-cell weights, by pointer.
struct CoverageGridView {
  const double* dirs = nullptr;
  const double *w_head = nullptr, *w_anterior = nullptr, *w_posterior = nullptr;
  double total_head = 0, total_anterior = 0, total_posterior = 0;
  std::int64_t size = 0;
};

COXA_HD double coverage_nan() { return std::numeric_limits<double>::quiet_NaN(); }

// The extrusion index (%) of a lateral edge at lce_deg whose surface lies edge_depth_mm from
// the head centre (coxa::extrusion_index_pct calls this).
COXA_HD double extrusion_index(double lce_deg, double edge_depth_mm, double head_radius_mm) {
  return 100.0 * (head_radius_mm - edge_depth_mm * sin(cov_deg_to_rad(lce_deg))) /
         (2.0 * head_radius_mm);
}

// The scans and sums evaluate directions 32 at a time: a block of 32 consecutive scan steps (or
// area cells) is one "lane" each. SerialLanes (the host, and the per-thread kernel) evaluates the
// 32 in turn; the per-warp coverage kernel (kernels/coverage_device.cu) evaluates them on a warp's
// 32 lanes at once. Either way the scan decides from the same 32 answers in angle order and the
// area cells are summed in the same order, so every backend gives the same measures to the bit.
inline constexpr int coverage_lanes = 32;

// The area sums of the cells found covered.
struct AreaSums {
  double head = 0, anterior = 0, posterior = 0;
};
COXA_HD AreaSums operator+(const AreaSums& a, const AreaSums& b) {
  return {a.head + b.head, a.anterior + b.anterior, a.posterior + b.posterior};
}
COXA_HD void add_cell(const CoverageGridView& g, std::int64_t e, AreaSums& s) {
  s.head += g.w_head[e];
  s.anterior += g.w_anterior[e];
  s.posterior += g.w_posterior[e];
}

struct SerialLanes {
  // Bit j set where covered_at_lane(j) (j = 0..31).
  template <typename F>
  COXA_HD std::uint32_t mask(const F& covered_at_lane) const {
    std::uint32_t m = 0;
    for (int j = 0; j < coverage_lanes; ++j)
      if (covered_at_lane(j)) m |= 1u << j;
    return m;
  }
  // The weights of the cells e with covered_at(e) >= 0, in the one order every backend sums in:
  // cell e into partial sum e mod 32 (in grid order), then the partials added pairwise as a
  // warp's butterfly adds them (partial i + partial i + 16, then + 8, 4, 2, 1).
  template <typename CoveredAt>
  COXA_HD AreaSums sum_cells(const CoverageGridView& g, const CoveredAt& covered_at) const {
    AreaSums p[coverage_lanes];
    for (std::int64_t e = 0; e < g.size; ++e)
      if (covered_at(e) >= 0) add_cell(g, e, p[e % coverage_lanes]);
    for (int off = coverage_lanes / 2; off > 0; off /= 2)
      for (int i = 0; i < off; ++i) p[i] = p[i] + p[i + off];
    return p[0];
  }
};

// In the plane spanned by `start` and `toward` (orthonormal), the last angle from `start`
// toward `toward` up to which the head stays covered (covered(direction) >= 0, holes narrower
// than centre_edge_hole_deg bridged); negative when `start` is not covered: then the first
// covered angle on the other side (toward -toward). Step k lies at k * centre_edge_step_deg
// (exact: the step is a power of two), scanned in blocks of 32 steps.
template <typename Lanes, typename Covered>
COXA_HD double rim_angle(const Lanes& lanes, const Covered& covered, Vec3 start, Vec3 toward) {
  const auto dir = [&](double deg) {
    const double a = cov_deg_to_rad(deg);
    return sin(a) * toward + cos(a) * start;
  };
  constexpr double step = centre_edge_step_deg;
  const auto covered_at_step = [&](int k) { return covered(dir(k * step)) >= 0; };
  // Covered at the start: scan outward, bridging holes; the edge is the last covered angle
  // before a gap of centre_edge_hole_deg, or 120 degrees.
  if (covered(dir(0.0)) >= 0) {
    double last = 0.0;
    for (int k0 = 1;; k0 += coverage_lanes) {
      const std::uint32_t m = lanes.mask([&](int j) { return covered_at_step(k0 + j); });
      for (int j = 0; j < coverage_lanes; ++j) {
        const double a = (k0 + j) * step;
        if (!(a <= 120.0 && a - last < centre_edge_hole_deg)) return last;
        if (m >> j & 1u) last = a;
      }
    }
  }
  for (int k0 = 1;; k0 += coverage_lanes) {
    const std::uint32_t m = lanes.mask([&](int j) { return covered_at_step(-(k0 + j)); });
    for (int j = 0; j < coverage_lanes; ++j) {
      const double a = -(k0 + j) * step;
      if (!(a >= -90.0)) return -90.0;
      if (m >> j & 1u) return a;
    }
  }
}

// In the plane spanned by superior (z) and `toward`, the last angle from vertical toward
// `toward` up to which the head stays covered; negative when vertical is not covered: then the
// first covered angle on the other side (a dysplastic hip's negative centre-edge angle).
template <typename Covered>
COXA_HD double centre_edge_angle(const Covered& covered, Vec3 toward) {
  return rim_angle(SerialLanes{}, covered, Vec3{0.0, 0.0, 1.0}, toward);
}

// The rim measures: LCE, ACE, Tonnis, extrusion index and version.
template <typename Lanes, typename Covered>
COXA_HD void rim_measures(const Lanes& lanes, const Covered& covered, double head_radius_mm, CoverageValues& c) {
  // posterior = -anterior, signed zeros included (the scan then sums the same zeros).
  const Vec3 vertical{0.0, 0.0, 1.0}, lateral{1.0, 0.0, 0.0}, anterior{0.0, 1.0, 0.0},
      posterior{-0.0, -1.0, -0.0};
  c.lce_deg = rim_angle(lanes, covered, vertical, lateral);
  c.ace_deg = rim_angle(lanes, covered, vertical, anterior);
  // Tonnis: from the sourcil's medial end (45 deg medial, or the nearest covered direction
  // toward vertical, in scan steps) to the lateral edge.
  const auto coronal = [](double deg) {
    const double a = cov_deg_to_rad(deg);
    return Vec3{sin(a), 0.0, cos(a)};
  };
  double medial_deg = -45.0;
  for (int k0 = 0;; k0 += coverage_lanes) {
    const std::uint32_t m =
        lanes.mask([&](int j) { return covered(coronal(-45.0 + (k0 + j) * centre_edge_step_deg)) >= 0; });
    int j = 0;
    for (; j < coverage_lanes; ++j) {
      medial_deg = -45.0 + (k0 + j) * centre_edge_step_deg;
      if (!(medial_deg < c.lce_deg) || (m >> j & 1u)) break;
    }
    if (j < coverage_lanes) break;
  }
  const double rm = covered(coronal(medial_deg)), rl = covered(coronal(c.lce_deg));
  if (rm > 0 && rl > 0) {
    const Vec3 pm = rm * coronal(medial_deg), pl = rl * coronal(c.lce_deg);
    c.acetabular_index_deg = cov_rad_to_deg(atan2(pl.z - pm.z, pl.x - pm.x));
  } else {
    c.acetabular_index_deg = coverage_nan();
  }
  // Extrusion index: the head's width lateral of the lateral edge over the head's diameter,
  // both along hip-frame x (the edge at the LCE, at its own depth). Nothing covered: 100 %.
  c.extrusion_index_pct = rl > 0 ? extrusion_index(c.lce_deg, rl, head_radius_mm) : 100.0;
  // Version: in the transverse plane through the head centre, the anterior and the posterior
  // rim (each scanned from straight anterior / posterior: the first covered direction toward
  // medial, or the last one toward lateral where the wall reaches past it); the angle of the
  // line from the posterior to the anterior rim point against +y, positive when the anterior
  // rim lies medial of the posterior one (an anteverted socket).
  const double ba = rim_angle(lanes, covered, anterior, lateral);
  const double bp = rim_angle(lanes, covered, posterior, lateral);
  const Vec3 da{sin(cov_deg_to_rad(ba)), cos(cov_deg_to_rad(ba)), 0.0},
      dp{sin(cov_deg_to_rad(bp)), -cos(cov_deg_to_rad(bp)), 0.0};
  const double ra = covered(da), rp = covered(dp);
  if (ra > 0 && rp > 0) {
    const Vec3 pa = ra * da, pp = rp * dp;
    c.acetabular_version_deg = cov_rad_to_deg(atan2(pp.x - pa.x, pa.y - pp.y));
  } else {
    c.acetabular_version_deg = coverage_nan();
  }
}

template <typename Covered>
COXA_HD void rim_measures(const Covered& covered, double head_radius_mm, CoverageValues& c) {
  rim_measures(SerialLanes{}, covered, head_radius_mm, c);
}

// The area measures: covered_at(e) >= 0 where grid direction e is covered, summed in the lanes'
// one order (SerialLanes::sum_cells).
template <typename Lanes, typename CoveredAt>
COXA_HD void area_measures(const Lanes& lanes, const CoverageGridView& g, const CoveredAt& covered_at,
                           CoverageValues& c) {
  const AreaSums s = lanes.sum_cells(g, covered_at);
  c.head_coverage_pct = 100.0 * s.head / g.total_head;
  c.anterior_wall_pct = 100.0 * s.anterior / g.total_anterior;
  c.posterior_wall_pct = 100.0 * s.posterior / g.total_posterior;
}

template <typename CoveredAt>
COXA_HD void area_measures(const CoverageGridView& g, const CoveredAt& covered_at, CoverageValues& c) {
  area_measures(SerialLanes{}, g, covered_at, c);
}

}  // namespace coxa::detail
