// The robust optimum over the neighbourhood of surgical error and the refinement of the grid
// optimum (coxa/robust_optimum.hpp, coxa/refine_optimum.hpp), on synthetic objectives whose
// answers are known by construction, and the neighbourhood against a brute-force definition.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>

#include "coxa/error.hpp"
#include "coxa/optimum.hpp"
#include "coxa/refine_optimum.hpp"
#include "coxa/robust_optimum.hpp"

namespace coxa {
namespace {

const double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// A 2-D rotation grid from lo to hi (deg) by step on both axes, and its axis values.
struct Grid2 {
  GridShape shape;
  std::vector<double> values;
};
Grid2 grid2(double lo, double hi, double step) {
  Grid2 g;
  for (double v = lo; v <= hi + 1e-9; v += step) g.values.push_back(v);
  g.shape.extent = {g.values.size(), g.values.size()};
  g.shape.step = {step, step};
  g.shape.kind = {AxisKind::rotation_deg, AxisKind::rotation_deg};
  return g;
}

template <class F>
std::vector<double> sample(const Grid2& g, F f) {
  std::vector<double> out;
  for (double a : g.values)
    for (double l : g.values) out.push_back(f(a, l));
  return out;
}

std::size_t flat_of(const Grid2& g, double a, double l) {
  std::size_t ia = 0, il = 0;
  for (std::size_t i = 0; i < g.values.size(); ++i) {
    if (std::abs(g.values[i] - a) < 1e-9) ia = i;
    if (std::abs(g.values[i] - l) < 1e-9) il = i;
  }
  return ia * g.values.size() + il;
}

SweepOptimum plain_optimum(const Grid2& g, const std::vector<double>& peak,
                           const std::vector<std::int32_t>& status) {
  const std::vector<double> lce(peak.size(), kNaN);
  OptimumSearch q;
  q.anterior_deg = &g.values;
  q.lateral_deg = &g.values;
  q.peak_pressure_mpa = &peak;
  q.status = &status;
  q.lce_deg = &lce;
  return find_optimum(q);
}

TEST(RobustOptimum, EqualsThePlainOptimumOnABowl) {
  const Grid2 g = grid2(-10, 40, 1);
  // A round bowl: the worst over a disc around a pose is least at the bowl's centre.
  const auto peak = sample(g, [](double a, double l) {
    return 2.0 + 0.01 * ((a - 15) * (a - 15) + (l - 10) * (l - 10));
  });
  const std::vector<std::int32_t> status(peak.size(), 0);
  const RobustMap map = robust_worst_case(g.shape, RobustRadius{4, 2}, peak, status);
  const RobustOptimum robust = find_robust_optimum(map, peak, status, nullptr);
  const SweepOptimum plain = plain_optimum(g, peak, status);
  ASSERT_TRUE(robust.found);
  ASSERT_TRUE(plain.found);
  EXPECT_EQ(plain.index, flat_of(g, 15, 10));
  EXPECT_EQ(robust.index, plain.index);
  // The worst case at the centre is the bowl's value on the radius: 2 + 0.01 * 4^2.
  EXPECT_NEAR(robust.worst_peak_pressure_mpa, 2.0 + 0.01 * 16, 1e-12);
  EXPECT_DOUBLE_EQ(robust.peak_pressure_mpa, 2.0);
  // A disc of radius 4 steps holds 49 grid points (Gauss circle problem, N(4) = 49).
  EXPECT_EQ(map.neighbours, 49u);
}

TEST(RobustOptimum, AvoidsANarrowPitBesideACliff) {
  const Grid2 g = grid2(-10, 40, 1);
  // A gentle bowl about (10, 10), a one-pose pit at (30, 30) lower than anything else, and a
  // cliff two degrees from the pit (anterior >= 32): aiming at the pit risks the cliff.
  const auto peak = sample(g, [](double a, double l) {
    if (a == 30 && l == 30) return 1.0;
    if (a >= 32) return 100.0;
    return 10.0 + 0.01 * ((a - 10) * (a - 10) + (l - 10) * (l - 10));
  });
  const std::vector<std::int32_t> status(peak.size(), 0);
  const RobustMap map = robust_worst_case(g.shape, RobustRadius{4, 2}, peak, status);
  const RobustOptimum robust = find_robust_optimum(map, peak, status, nullptr);
  const SweepOptimum plain = plain_optimum(g, peak, status);
  ASSERT_TRUE(robust.found);
  EXPECT_EQ(plain.index, flat_of(g, 30, 30));
  EXPECT_EQ(map.worst_mpa[flat_of(g, 30, 30)], 100.0);
  EXPECT_NE(robust.index, plain.index);
  EXPECT_EQ(robust.index, flat_of(g, 10, 10));
  EXPECT_NEAR(robust.worst_peak_pressure_mpa, 10.0 + 0.01 * 16, 1e-12);
}

TEST(RobustOptimum, AdmissibilityMaskAndTiesToTheLowestIndex) {
  const Grid2 g = grid2(0, 20, 1);
  const std::vector<double> peak(g.shape.poses(), 3.0);  // flat: every worst case ties
  const std::vector<std::int32_t> status(peak.size(), 0);
  const RobustMap map = robust_worst_case(g.shape, RobustRadius{4, 2}, peak, status);
  RobustOptimum r = find_robust_optimum(map, peak, status, nullptr);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.index, flat_of(g, 4, 4));  // the first pose whose disc lies in the grid
  std::vector<std::uint8_t> admissible(peak.size(), 0);
  admissible[flat_of(g, 12, 7)] = 1;
  admissible[flat_of(g, 0, 0)] = 1;  // admissible but on the edge
  r = find_robust_optimum(map, peak, status, &admissible);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.index, flat_of(g, 12, 7));
  EXPECT_EQ(r.candidates, 1u);
  EXPECT_EQ(r.edge_excluded, 1u);
}

// The neighbourhood (offset list) and the worst-case map against the definition written out:
// every pair of poses of random N-D grids of mixed axis kinds, radii and steps.
TEST(RobustOptimum, NeighbourhoodAndWorstCaseMatchBruteForceOnRandomGrids) {
  std::mt19937 rng(19);
  const double steps[] = {0.5, 1, 2, 2.5, 3, 5};
  for (int trial = 0; trial < 60; ++trial) {
    GridShape s;
    const std::size_t n = 1 + rng() % 4;
    for (std::size_t i = 0; i < n; ++i) {
      s.extent.push_back(1 + rng() % (n <= 2 ? 9 : 5));
      s.step.push_back(steps[rng() % 6]);
      s.kind.push_back(rng() % 2 ? AxisKind::rotation_deg : AxisKind::translation_mm);
    }
    const RobustRadius r{static_cast<double>(rng() % 13) * 0.5, static_cast<double>(rng() % 9) * 0.5};
    const std::size_t poses = s.poses();
    std::vector<double> value(poses);
    std::vector<std::int32_t> status(poses, 0);
    std::uniform_real_distribution<double> u(0, 10);
    for (std::size_t p = 0; p < poses; ++p) {
      value[p] = u(rng);
      if (rng() % 23 == 0) status[p] = 1;
      if (rng() % 29 == 0) value[p] = kNaN;
    }
    const std::vector<int> offsets = neighbourhood_offsets(s, r);
    std::set<std::vector<int>> offset_set;
    for (std::size_t o = 0; o < offsets.size() / n; ++o)
      offset_set.insert(std::vector<int>(offsets.begin() + o * n, offsets.begin() + (o + 1) * n));
    // The size of a full neighbourhood, counted in a grid padded far beyond the radius.
    GridShape padded = s;
    std::vector<std::size_t> centre(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double rad = s.kind[i] == AxisKind::rotation_deg ? r.deg : r.mm;
      const std::size_t m = s.extent[i] > 1 ? static_cast<std::size_t>(rad / s.step[i]) + 2 : 0;
      padded.extent[i] = 2 * m + 1;
      centre[i] = m;
    }
    std::size_t full = 0;
    for (std::size_t q = 0; q < padded.poses(); ++q)
      full += within_radius(padded, r, centre, unflatten(padded, q)) ? 1 : 0;
    ASSERT_EQ(offset_set.size(), full) << "trial " << trial;

    // The lines are shared among threads: 1, 2 and 5 threads (more than some grids have lines)
    // must each give the brute force's worst cases exactly.
    const RobustMap map = robust_worst_case(s, r, value, status, 1);
    for (int threads : {2, 5}) {
      const RobustMap shared = robust_worst_case(s, r, value, status, threads);
      ASSERT_EQ(shared.worst_mpa.size(), map.worst_mpa.size());
      for (std::size_t p = 0; p < poses; ++p)
        EXPECT_EQ(shared.worst_mpa[p], map.worst_mpa[p]) << "trial " << trial << " pose " << p << ", " << threads << " threads";
      EXPECT_EQ(shared.eligible, map.eligible) << "trial " << trial;
    }
    ASSERT_EQ(map.neighbours, full);
    for (std::size_t p = 0; p < poses; ++p) {
      const auto a = unflatten(s, p);
      double worst = -kInf;
      std::size_t in_grid = 0;
      for (std::size_t q = 0; q < poses; ++q) {
        const auto b = unflatten(s, q);
        std::vector<int> d(n);
        for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<int>(b[i]) - static_cast<int>(a[i]);
        const bool inside = within_radius(s, r, a, b);
        ASSERT_EQ(inside, offset_set.count(d) == 1) << "trial " << trial << " pose " << p;
        if (!inside) continue;
        ++in_grid;
        worst = std::max(worst, status[q] == 0 && std::isfinite(value[q]) ? value[q] : kInf);
      }
      EXPECT_EQ(map.worst_mpa[p], worst) << "trial " << trial << " pose " << p;
      EXPECT_EQ(map.eligible[p] == 1, in_grid == full) << "trial " << trial << " pose " << p;
    }
  }
}

TEST(RobustOptimum, EdgeFailedNeighboursAndUnsweptAxes) {
  // 1-D, 11 poses 1 deg apart, radius 2 deg: only poses 2..8 have their whole neighbourhood.
  GridShape s{{11}, {1.0}, {AxisKind::rotation_deg}};
  std::vector<double> peak{0.5, 5, 5, 5, 5, 4, 5, 5, 5, 5, 5};
  std::vector<std::int32_t> status(11, 0);
  RobustMap map = robust_worst_case(s, RobustRadius{2, 0}, peak, status);
  for (std::size_t p = 0; p < 11; ++p) EXPECT_EQ(map.eligible[p], p >= 2 && p <= 8 ? 1 : 0) << p;
  RobustOptimum r = find_robust_optimum(map, peak, status, nullptr);
  ASSERT_TRUE(r.found);
  EXPECT_NE(r.index, 0u);  // the lowest peak sits on the edge: not shown robust
  EXPECT_EQ(r.edge_excluded, 4u);
  EXPECT_EQ(r.index, 2u);  // every eligible worst case is 5; the lowest index wins
  // A failed pose makes its neighbours' worst case unknown (+inf), and they cannot win.
  status[5] = 2;
  map = robust_worst_case(s, RobustRadius{2, 0}, peak, status);
  for (std::size_t p = 3; p <= 7; ++p) EXPECT_EQ(map.worst_mpa[p], kInf) << p;
  r = find_robust_optimum(map, peak, status, nullptr);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.index, 2u);
  EXPECT_EQ(r.unknown_excluded, 4u);  // 3, 4, 6, 7 (5 itself failed)
  // A grid smaller than the neighbourhood: no pose can be shown robust.
  GridShape small{{3}, {1.0}, {AxisKind::rotation_deg}};
  const std::vector<double> p3{1, 2, 3};
  const std::vector<std::int32_t> s3(3, 0);
  r = find_robust_optimum(robust_worst_case(small, RobustRadius{2, 0}, p3, s3), p3, s3, nullptr);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.edge_excluded, 3u);
  // An axis of one value is not swept: it takes no offset and cuts no neighbourhood.
  GridShape with_fixed{{11, 1}, {1.0, 1.0}, {AxisKind::rotation_deg, AxisKind::translation_mm}};
  map = robust_worst_case(with_fixed, RobustRadius{2, 2}, peak, std::vector<std::int32_t>(11, 0));
  EXPECT_EQ(map.neighbours, 5u);
  EXPECT_EQ(map.eligible[5], 1);
  // Radius 0 on an axis's kind: the axis takes no offsets (only the pose itself).
  map = robust_worst_case(s, RobustRadius{0, 3}, peak, std::vector<std::int32_t>(11, 0));
  EXPECT_EQ(map.neighbours, 1u);
  EXPECT_EQ(map.worst_mpa, peak);
}

TEST(RobustOptimum, RejectsBadRadiiAndShapes) {
  GridShape s{{4}, {1.0}, {AxisKind::rotation_deg}};
  const std::vector<double> p(4, 1.0);
  const std::vector<std::int32_t> st(4, 0);
  EXPECT_THROW(robust_worst_case(s, RobustRadius{-1, 2}, p, st), ConfigError);
  EXPECT_THROW(robust_worst_case(s, RobustRadius{4, kNaN}, p, st), ConfigError);
  EXPECT_THROW(robust_worst_case(s, RobustRadius{4, 2}, std::vector<double>(3, 1.0), st),
               ConfigError);
  GridShape bad{{4}, {0.0}, {AxisKind::rotation_deg}};
  EXPECT_THROW(robust_worst_case(bad, RobustRadius{4, 2}, p, st), ConfigError);
}

// The size: a 1-deg grid of -10..40 x -10..40 x -10..10 (54,621 poses), radius 4 deg
// (257 poses per ball): checked against brute force at sampled poses (its speed: bench/).
TEST(RobustOptimum, FiftyFourThousandPosesMatchBruteForce) {
  GridShape s{{51, 51, 21}, {1, 1, 1}, {AxisKind::rotation_deg, AxisKind::rotation_deg, AxisKind::rotation_deg}};
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(1, 20);
  std::vector<double> peak(s.poses());
  for (double& v : peak) v = u(rng);
  const std::vector<std::int32_t> status(peak.size(), 0);
  const RobustMap map = robust_worst_case(s, RobustRadius{4, 2}, peak, status);
  const RobustOptimum r = find_robust_optimum(map, peak, status, nullptr);
  EXPECT_EQ(map.neighbours, 257u);  // lattice points in a ball of radius 4: 257
  EXPECT_TRUE(r.found);
  for (std::size_t p = 0; p < s.poses(); p += 997) {
    const auto a = unflatten(s, p);
    double worst = -kInf;
    for (std::size_t q = 0; q < s.poses(); ++q)
      if (within_radius(s, RobustRadius{4, 2}, a, unflatten(s, q))) worst = std::max(worst, peak[q]);
    EXPECT_EQ(map.worst_mpa[p], worst) << p;
  }
}

// ---- refinement ----

// The evaluator over a known objective, checking that no pose leaves the sweep's ranges.
struct Synthetic {
  std::vector<RefineAxis> axes;
  std::function<double(const std::vector<double>&)> f;
  std::function<bool(const std::vector<double>&)> admissible = [](const std::vector<double>&) { return true; };
  std::size_t outside = 0;
  std::vector<LocalPose> operator()(const LocalGrid& g) {
    std::vector<LocalPose> out;
    std::vector<std::size_t> k(g.size(), 0);
    while (true) {
      std::vector<double> x(g.size());
      for (std::size_t i = 0; i < g.size(); ++i) {
        x[i] = g[i][k[i]];
        if (x[i] < axes[i].lo - 1e-9 || x[i] > axes[i].hi + 1e-9) ++outside;
      }
      out.push_back(LocalPose{0, f(x), admissible(x)});
      std::size_t i = g.size();
      while (i > 0 && ++k[i - 1] == g[i - 1].size()) k[--i] = 0;
      if (i == 0) break;
    }
    return out;
  }
};

// The best grid pose of a regular grid of the axes (the sweep's optimum), by brute force.
std::vector<double> grid_best(const Synthetic& s, double* value) {
  const std::size_t n = s.axes.size();
  std::vector<std::vector<double>> values(n);
  for (std::size_t i = 0; i < n; ++i)
    for (double v = s.axes[i].lo; v <= s.axes[i].hi + 1e-9; v += s.axes[i].step) values[i].push_back(v);
  std::vector<std::size_t> k(n, 0);
  std::vector<double> best;
  *value = kInf;
  while (true) {
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = values[i][k[i]];
    if (s.admissible(x) && s.f(x) < *value) {
      *value = s.f(x);
      best = x;
    }
    std::size_t i = n;
    while (i > 0 && ++k[i - 1] == values[i - 1].size()) k[--i] = 0;
    if (i == 0) break;
  }
  return best;
}

TEST(RefineOptimum, FindsAnOffGridMinimumOfAQuadraticToHalfADegree) {
  Synthetic s;
  s.axes = {{-10, 40, 5, AxisKind::rotation_deg}, {-10, 40, 5, AxisKind::rotation_deg}};
  // Anisotropic, correlated, minimum (13.3, 7.8) between grid poses.
  s.f = [](const std::vector<double>& x) {
    const double a = x[0] - 13.3, l = x[1] - 7.8;
    return 3.0 + 0.02 * a * a + 0.05 * l * l + 0.015 * a * l;
  };
  double v0 = 0;
  const std::vector<double> start = grid_best(s, &v0);
  const RefinedOptimum r = refine_optimum(s.axes, start, v0, std::ref(s));
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.pose[0], 13.3, 0.5);
  EXPECT_NEAR(r.pose[1], 7.8, 0.5);
  EXPECT_LE(r.step[0], 0.5);
  EXPECT_LE(r.step[1], 0.5);
  EXPECT_LT(r.objective, v0);
  EXPECT_DOUBLE_EQ(r.objective, s.f(r.pose));
  EXPECT_EQ(s.outside, 0u);
  EXPECT_LE(r.evaluations, 200u);  // a few local grids of 9, not a fine global grid (10,201)
  std::printf("refined (%.4f, %.4f) from (%.1f, %.1f) in %zu rounds, %zu poses\n", r.pose[0],
              r.pose[1], start[0], start[1], r.rounds, r.evaluations);
}

TEST(RefineOptimum, ThreeAxesWithATranslation) {
  Synthetic s;
  s.axes = {{-10, 40, 5, AxisKind::rotation_deg},
            {-10, 40, 5, AxisKind::rotation_deg},
            {0, 10, 2, AxisKind::translation_mm}};
  s.f = [](const std::vector<double>& x) {
    const double a = x[0] - 21.7, l = x[1] - 12.2, m = x[2] - 3.3;
    return 1.0 + 0.02 * a * a + 0.03 * l * l + 0.4 * m * m;
  };
  double v0 = 0;
  const std::vector<double> start = grid_best(s, &v0);
  const RefinedOptimum r = refine_optimum(s.axes, start, v0, std::ref(s));
  EXPECT_NEAR(r.pose[0], 21.7, 0.5);
  EXPECT_NEAR(r.pose[1], 12.2, 0.5);
  EXPECT_NEAR(r.pose[2], 3.3, 0.25);
  EXPECT_LE(r.step[2], 0.25);
  EXPECT_EQ(s.outside, 0u);
}

TEST(RefineOptimum, StaysInsideTheRangesAndTheAdmissibleSet) {
  Synthetic s;
  s.axes = {{-10, 40, 5, AxisKind::rotation_deg}, {-10, 40, 5, AxisKind::rotation_deg}};
  // The unconstrained minimum lies beyond the range's end (anterior 47): the refinement ends on
  // the range's edge, never past it.
  s.f = [](const std::vector<double>& x) {
    return 1.0 + 0.01 * (x[0] - 47) * (x[0] - 47) + 0.01 * (x[1] - 11.6) * (x[1] - 11.6);
  };
  double v0 = 0;
  // Why the start first: v0 is set by grid_best, and argument order is unspecified.
  std::vector<double> start = grid_best(s, &v0);
  RefinedOptimum r = refine_optimum(s.axes, start, v0, std::ref(s));
  EXPECT_EQ(s.outside, 0u);
  EXPECT_DOUBLE_EQ(r.pose[0], 40.0);
  EXPECT_NEAR(r.pose[1], 11.6, 0.5);
  // An admissibility limit at anterior <= 31.2 (as a coverage limit would be): the refined pose
  // respects it and gets within a step of 0.5 of it.
  s.admissible = [](const std::vector<double>& x) { return x[0] <= 31.2; };
  start = grid_best(s, &v0);
  r = refine_optimum(s.axes, start, v0, std::ref(s));
  EXPECT_LE(r.pose[0], 31.2);
  EXPECT_GT(r.pose[0], 31.2 - 0.5);
  // An axis of one value stays put and costs no poses along it.
  s.axes = {{-10, 40, 5, AxisKind::rotation_deg}, {11.6, 11.6, 5, AxisKind::rotation_deg}};
  s.admissible = [](const std::vector<double>&) { return true; };
  start = grid_best(s, &v0);
  r = refine_optimum(s.axes, start, v0, std::ref(s));
  EXPECT_DOUBLE_EQ(r.pose[1], 11.6);
  EXPECT_DOUBLE_EQ(r.pose[0], 40.0);
}

TEST(RefineOptimum, RejectsAStartOutsideTheRangeAndAWrongEvaluator) {
  const std::vector<RefineAxis> axes{{0, 10, 5, AxisKind::rotation_deg}};
  const LocalEvaluator none = [](const LocalGrid&) { return std::vector<LocalPose>{}; };
  EXPECT_THROW(refine_optimum(axes, {12.0}, 1.0, none), ConfigError);
  EXPECT_THROW(refine_optimum(axes, {5.0}, 1.0, none), ConfigError);  // 0 poses for 3
  EXPECT_THROW(refine_optimum({{0, 10, 0, AxisKind::rotation_deg}}, {5.0}, 1.0, none), ConfigError);
}

}  // namespace
}  // namespace coxa
