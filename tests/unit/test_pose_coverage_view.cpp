// The per-pose coverage written once for host and device (src/pose/pose_coverage_view.hpp,
// coverage_scan.hpp) against the host code it replaced (tests/pose_coverage_oracle.hpp: the old
// Eigen templates and lookups, verbatim), to the bit: on the CT phantom's label maps and on a
// mesh model's ray-cast maps (the rim-point measures and the area sums to 1e-12, see
// expect_same_bits), for many seeded random poses - centred ones (the map-back's exact
// branch, o + t = R o), off-centre ones with translations up to 4 mm (the shell branch, one and
// two radius steps) and the unmoved pose - and for measure_coverage over an analytic depth.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>
#include <string>

#include "coxa/ct_prepare.hpp"
#include "coxa/osteotomy.hpp"
#include "coxa/phantom.hpp"
#include "coxa/pose_coverage.hpp"
#include "coxa/prepare.hpp"
#include "coxa/segmentation.hpp"
#include "coxa/units.hpp"
#include "geometry/coverage_measures.hpp"
#include "pose/sweep_tables.hpp"
#include "pose_coverage_oracle.hpp"

namespace coxa {
namespace {

// Against the oracle: the measures the bins decide (LCE, ACE: multiples of the scan step) to the
// bit; the three percentages (sums of the area cells covered) to 1e-11 %, because the shared code
// adds the cells in 32 interleaved partial sums (the order a warp adds them in, SerialLanes in
// coverage_scan.hpp) and the oracle in grid order, whose rounding over 32,400 terms reaches a
// few hundred ulp (seen: 2.4e-12 % of 56 %); one cell found differently would move them by its
// weight, over 100 times that tolerance for the smallest cell (checked below, seen: 2.6e-8 %); the three computed from
// rim points (Tonnis, extrusion index, version: products, differences, atan2 and the shell's |q|)
// to 1e-12 (degrees or %), because GCC contracts multiply-adds into FMAs (-march=native)
// differently in the Eigen expressions than in the plain ones: a few ulp of the rim points, which
// the differences near a zero angle or index amplify in relative terms (seen: 4e-15). A lookup
// that changed bin would move them by far more. Shared code against shared code: every measure
// to the bit (same_code).
enum class Against { oracle, same_code };
constexpr double kAreaSumTolerancePct = 1e-11;
void expect_same_bits(const Coverage& a, const Coverage& b, const std::string& what, double* worst = nullptr,
                      Against against = Against::oracle) {
  const double x[] = {a.lce_deg, a.ace_deg, a.acetabular_index_deg, a.head_coverage_pct,
                      a.extrusion_index_pct, a.anterior_wall_pct, a.posterior_wall_pct, a.acetabular_version_deg};
  const double y[] = {b.lce_deg, b.ace_deg, b.acetabular_index_deg, b.head_coverage_pct,
                      b.extrusion_index_pct, b.anterior_wall_pct, b.posterior_wall_pct, b.acetabular_version_deg};
  const bool from_bins[] = {true, true, false, false, false, false, false, false};
  const bool area_sum[] = {false, false, false, true, false, true, true, false};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(std::isnan(x[i]), std::isnan(y[i])) << what << ", measure " << i;
    if (against == Against::same_code || from_bins[i] || std::isnan(x[i]) || std::isnan(y[i])) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(x[i]), std::bit_cast<std::uint64_t>(y[i]))
          << what << ", measure " << i << ": " << x[i] << " vs " << y[i];
    } else if (area_sum[i]) {
      EXPECT_NEAR(x[i], y[i], kAreaSumTolerancePct) << what << ", measure " << i;
    } else {
      EXPECT_NEAR(x[i], y[i], 1e-12) << what << ", measure " << i;
      if (worst) *worst = std::max(*worst, std::abs(x[i] - y[i]));
    }
  }
}

struct Case {
  JointModel model;
  Fragment fragment;
  std::unique_ptr<PoseCoverage> coverage;
};

const Case& ct_phantom() {
  static const std::unique_ptr<Case> c = [] {
    auto k = std::make_unique<Case>();
    PhantomSpec s;
    s.lce_deg = 15.0;
    s.nx = s.ny = 176;
    s.nz = 150;
    s.spacing_xy_mm = s.spacing_z_mm = 0.75;
    const HuVolume ct = make_phantom(s);
    SegmentationOptions so;
    so.side = s.side;
    LabelVolume labels = segment_hip(ct, so);
    k->model = prepare_from_ct(ct, labels, s.side, JointSurfaceConfig{});
    k->fragment = cut_fragment(k->model, &labels, cut_from_config(OsteotomyConfig{}, k->model));
    k->coverage = std::make_unique<PoseCoverage>(k->model, labels, k->fragment, JointSurfaceConfig{});
    return k;
  }();
  return *c;
}

const Case& mesh_hip() {
  static const std::unique_ptr<Case> c = [] {
    auto k = std::make_unique<Case>();
    AnalyticHip hip;
    hip.rings = 24;
    k->model = prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{});
    k->fragment = cut_fragment(k->model, nullptr, cut_from_config(OsteotomyConfig{}, k->model));
    k->coverage = std::make_unique<PoseCoverage>(k->model, k->fragment, JointSurfaceConfig{});
    return k;
  }();
  return *c;
}

// Seeded random poses: rotations up to 30 degrees about each axis; half of them centred
// (t = R o - o, so the fragment turns about the head centre and the map-back is exact), the
// rest translated up to 4 mm per axis (the shell map-back, over 1 mm off: two radius steps).
std::vector<Pose> random_poses(const Case& c, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-30.0, 30.0), shift(-4.0, 4.0);
  const Eigen::Vector3d o = c.fragment.cut.center_mm - c.model.head_center_mm;
  std::vector<Pose> poses{Pose{}};
  for (int i = 0; i < n; ++i) {
    Pose p;
    p.anterior_deg = angle(rng);
    p.lateral_deg = angle(rng);
    p.axial_deg = angle(rng);
    if (i % 2 == 0)
      p.translation_mm = pose_rotation(p) * o - o;
    else
      p.translation_mm = Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
    poses.push_back(p);
  }
  return poses;
}

void expect_equal_to_old_host_code(const Case& c, unsigned seed) {
  const oracle::OldPoseCoverage old{c.coverage->view()};
  int exact = 0, shell = 0;
  double worst = 0;
  for (const Pose& p : random_poses(c, 120, seed)) {
    const std::string what = "pose (" + std::to_string(p.anterior_deg) + ", " + std::to_string(p.lateral_deg) +
                             ", " + std::to_string(p.axial_deg) + ") t (" + std::to_string(p.translation_mm.x()) +
                             ", " + std::to_string(p.translation_mm.y()) + ", " +
                             std::to_string(p.translation_mm.z()) + ")";
    expect_same_bits(c.coverage->at(p), old.at(p), what, &worst);
    expect_same_bits(c.coverage->label_coverage(p), old.label_coverage(p), what + " (label)");
    // The shared code over the pose as the kernels receive it (pose_transform), as the GPU runs it.
    double r9[9], t3[3];
    pose_transform(p, r9, t3);
    const Coverage shared = detail::to_coverage(detail::pose_coverage(c.coverage->view(), r9, t3));
    expect_same_bits(shared, old.at(p), what + " (shared)");
    // PoseCoverage::at is the shared code.
    expect_same_bits(c.coverage->at(p), shared, what + " (at)", nullptr, Against::same_code);
    (old.moved(p).exact ? exact : shell) += 1;
  }
  std::printf("[ coverage ] %d centred and %d translated poses; rim-point measures at most %.3g from the old code\n",
              exact, shell, worst);
  // Both map-back branches were exercised.
  EXPECT_GT(exact, 10);
  EXPECT_GT(shell, 10);
}

TEST(PoseCoverageView, EqualsTheOldHostCodeToTheBitOnTheCtPhantom) {
  expect_equal_to_old_host_code(ct_phantom(), 20261220u);
}

TEST(PoseCoverageView, EqualsTheOldHostCodeToTheBitOnAMeshModel) {
  expect_equal_to_old_host_code(mesh_hip(), 7u);
}

// The per-cell skip (fragment_clearance.hpp): each area cell's clearance is the angle to the
// nearest bin holding a fragment depth (brute force over every bin) less half a bin's diagonal
// and 0.05 degrees, at least 0.
void expect_clearance_is_the_nearest_fragment_bin(const Case& c) {
  const detail::PoseCoverageView v = c.coverage->view();
  ASSERT_NE(v.grid_clearance_deg, nullptr);
  const double bin = 1.0 / v.inv_bin_rad;
  std::vector<Eigen::Vector3d> held;
  for (std::int64_t it = 0; it < v.n_theta; ++it)
    for (std::int64_t ip = 0; ip < v.n_phi; ++ip)
      if (v.fragment[it * v.n_phi + ip] >= 0.0f) {
        const double th = static_cast<double>(it) * bin, ph = static_cast<double>(ip) * bin;
        held.emplace_back(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      }
  ASSERT_FALSE(held.empty());
  const double slop_deg = rad_to_deg(0.5 * std::numbers::sqrt2 * bin) + 0.05;
  int zero = 0, checked = 0;
  for (std::int64_t e = 0; e < v.grid.size; e += 37) {
    const Eigen::Vector3d d(v.grid.dirs[3 * e], v.grid.dirs[3 * e + 1], v.grid.dirs[3 * e + 2]);
    double best = std::numbers::pi;
    for (const Eigen::Vector3d& h : held) best = std::min(best, std::acos(std::clamp(d.dot(h), -1.0, 1.0)));
    const double expected = std::max(0.0, rad_to_deg(best) - slop_deg);
    EXPECT_NEAR(v.grid_clearance_deg[e], expected, 1e-4) << "cell " << e;
    zero += expected == 0.0;
    ++checked;
  }
  // Both kinds were checked: cells at the fragment and cells away from it.
  EXPECT_GT(zero, 0);
  EXPECT_LT(zero, checked);
}

TEST(PoseCoverageView, ClearanceIsTheAngleToTheNearestFragmentBin) {
  expect_clearance_is_the_nearest_fragment_bin(ct_phantom());
  expect_clearance_is_the_nearest_fragment_bin(mesh_hip());
}

// A cell is skipped when its clearance exceeds the pose's reach (its rotation angle plus the
// shell map-back's offset angle): then its first fragment lookup must find no fragment, so the
// skipped cell's depth is the fixed pelvis's and every measure equals the unskipped code's to the
// bit. Checked cell by cell for seeded random poses of rotations to 60 degrees per axis and
// translations to 6 mm (both map-back branches), and the unmoved pose.
void expect_skipped_cells_see_no_fragment(const Case& c, unsigned seed) {
  const detail::PoseCoverageView v = c.coverage->view();
  detail::PoseCoverageView unskipped = v;
  unskipped.grid_clearance_deg = nullptr;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-60.0, 60.0), shift(-6.0, 6.0);
  std::vector<Pose> poses{Pose{}};
  for (int i = 0; i < 60; ++i) {
    Pose p;
    p.anterior_deg = angle(rng) / (1 + i % 3);  // small turns too, where most cells are skipped
    p.lateral_deg = angle(rng) / (1 + i % 3);
    p.axial_deg = angle(rng) / (1 + i % 3);
    if (i % 2) p.translation_mm = Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
    poses.push_back(p);
  }
  double skipped = 0, cells = 0;
  for (const Pose& p : poses) {
    double r9[9], t3[3];
    pose_transform(p, r9, t3);
    const detail::CoverageMove m = detail::coverage_move(v, r9, t3);
    for (std::int64_t e = 0; e < v.grid.size; ++e) {
      if (!(v.grid_clearance_deg[e] > m.reach_deg)) continue;
      const detail::Vec3 d{v.grid.dirs[3 * e], v.grid.dirs[3 * e + 1], v.grid.dirs[3 * e + 2]};
      // With no fixed depth the result is the moved fragment's depth alone.
      ASSERT_EQ(detail::coverage_depth(v, m, d, -1.0), -1.0)
          << "cell " << e << " skipped at reach " << m.reach_deg << " deg (clearance "
          << v.grid_clearance_deg[e] << ") sees the fragment";
      ++skipped;
    }
    cells += static_cast<double>(v.grid.size);
    expect_same_bits(detail::to_coverage(detail::pose_label_coverage(v, r9, t3)),
                     detail::to_coverage(detail::pose_label_coverage(unskipped, r9, t3)), "skip vs no skip",
                     nullptr, Against::same_code);
  }
  std::printf("[ coverage ] %.1f %% of the area cells skipped over %zu poses\n", 100.0 * skipped / cells,
              poses.size());
  EXPECT_GT(skipped, 0.0);
}

TEST(PoseCoverageView, SkippedCellsSeeNoFragmentAndChangeNoMeasure) {
  expect_skipped_cells_see_no_fragment(ct_phantom(), 17u);
  expect_skipped_cells_see_no_fragment(mesh_hip(), 18u);
}

// The view describes the maps it was taken from: bins cover the sphere, the area grid is
// coverage_grid's, the calibration is calibration()'s.
TEST(PoseCoverageView, DescribesThePoseCoverage) {
  const Case& c = ct_phantom();
  const detail::PoseCoverageView v = c.coverage->view();
  EXPECT_EQ(v.n_phi, 2 * (v.n_theta - 1));
  EXPECT_DOUBLE_EQ(v.inv_bin_rad, 180.0 / c.coverage->bin_deg() / std::numbers::pi);
  EXPECT_EQ(v.grid.size, static_cast<std::int64_t>(detail::coverage_grid().size()));
  EXPECT_EQ(v.grid.dirs, detail::coverage_grid().dirs.data());
  // The area sums' tolerance against the oracle (expect_same_bits) is far below what one cell
  // found differently moves them by.
  double smallest_pct = 100.0;
  for (std::int64_t e = 0; e < v.grid.size; ++e) {
    if (v.grid.w_head[e] > 0) smallest_pct = std::min(smallest_pct, 100.0 * v.grid.w_head[e] / v.grid.total_head);
    if (v.grid.w_anterior[e] > 0)
      smallest_pct = std::min(smallest_pct, 100.0 * v.grid.w_anterior[e] / v.grid.total_anterior);
    if (v.grid.w_posterior[e] > 0)
      smallest_pct = std::min(smallest_pct, 100.0 * v.grid.w_posterior[e] / v.grid.total_posterior);
  }
  EXPECT_GT(smallest_pct, 100 * kAreaSumTolerancePct);
  EXPECT_EQ(v.lce_offset_deg, c.coverage->calibration().lce_deg);
  EXPECT_EQ(v.shell_radius_mm, c.coverage->shell_radius_mm());
  EXPECT_EQ(v.head_radius_mm, c.model.head_radius_mm);
}

// measure_coverage over any depth function runs the shared measures too: against the old
// templates over an analytic depth (a sphere of radius 26 mm about a point 3 mm lateral and
// 2 mm anterior of the head centre, cut off below a plane tilted 20 degrees), to the bit.
TEST(PoseCoverageView, MeasureCoverageEqualsTheOldTemplatesOnAnAnalyticDepth) {
  const double head_radius = 25.0, max_gap = 2.0;
  const AcetabularDepth depth = [](const Eigen::Vector3d& d) {
    const Eigen::Vector3d a(3.0, 2.0, 0.0);
    const double b = d.dot(-a), disc = b * b - (a.squaredNorm() - 26.0 * 26.0);
    const double r = -b + std::sqrt(disc);  // the ray from the head centre to the sphere
    const Eigen::Vector3d n(std::sin(deg_to_rad(20.0)), 0.0, std::cos(deg_to_rad(20.0)));
    return (r * d).dot(n) > -4.0 ? r : -1.0;
  };
  const Coverage got = measure_coverage(depth, head_radius, max_gap);
  Coverage want;
  auto covered = [&](const Eigen::Vector3d& d) {
    const double r = depth(d);
    return covers_head(r, head_radius, max_gap) ? r : -1.0;
  };
  oracle::rim_measures(covered, head_radius, want);
  const detail::CoverageGrid& g = detail::coverage_grid();
  double head = 0, anterior = 0, posterior = 0;
  for (std::size_t e = 0; e < g.size(); ++e) {
    if (covered(Eigen::Vector3d(g.dirs[3 * e], g.dirs[3 * e + 1], g.dirs[3 * e + 2])) < 0) continue;
    head += g.w_head[e];
    anterior += g.w_anterior[e];
    posterior += g.w_posterior[e];
  }
  want.head_coverage_pct = 100.0 * head / g.total_head;
  want.anterior_wall_pct = 100.0 * anterior / g.total_anterior;
  want.posterior_wall_pct = 100.0 * posterior / g.total_posterior;
  expect_same_bits(got, want, "analytic depth");
  // And the measures mean something here: the rim is covered laterally past vertical.
  EXPECT_GT(got.lce_deg, 0.0);
  EXPECT_GT(got.head_coverage_pct, 0.0);
}

}  // namespace
}  // namespace coxa
