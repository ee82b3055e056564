// The closed forms of physics.md section 5 through the whole path: an analytic cap written
// as an STL, read back, turned into springs by prepare, solved; errors shown to fall with
// refinement (second order) and to be under 1 % at about 20k triangles.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "pose/spring_constants.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

constexpr double kSocketRadius = 25.0;  // mm: pressure acts on the acetabular surface
constexpr double kHeadRadius = 21.0;    // mm: 4 mm joint space
constexpr double kForce = 3.3 * 60.0 * 9.80665;  // N, the seed's 3.3 BW for 60 kg
const double kPi = std::numbers::pi;

struct Level {
  int rings;
  std::size_t triangles;
  double peak_error, amplitude_error, mean_error;
};

// Solves the cap under a load pushing the pelvis straight down onto the head (the pole of the
// cap is superior, so the load axis is the cap axis) and compares with p0.
Level solve_level(double half_angle_deg, int rings, SpringModel springs, double p0) {
  const JointModel model = test::cap_model_through_mesh_path(kSocketRadius, kHeadRadius,
                                                             half_angle_deg, rings, "cf");
  const MechanicsParams p = test::params_with_load(model, kForce, -Eigen::Vector3d::UnitZ(),
                                                   springs, PelvisDofs::translation);
  const ContactResult r = solve_contact(model, p);
  EXPECT_EQ(r.status, SolveStatus::ok) << r.message;
  // Every spring is compressed (cos theta > 0 over the whole cap): nothing is pruned.
  for (auto a : r.active) EXPECT_EQ(a, 1);
  const double kn = detail::normal_modulus_mpa(p.youngs_modulus_mpa, p.poisson_ratio) /
                    model.surface.thickness_mm[0];
  const double amplitude = kn * (-r.displacement[2]);  // p0 = kn * delta at the pole
  Level level{rings, model.surface.size(), std::abs(r.peak_pressure_mpa - p0) / p0,
              std::abs(amplitude - p0) / p0, 0.0};
  // Mean over the contact of p0 cos(theta): p0 (1 - cos^2 a)/(2 (1 - cos a)) = p0 (1 + cos a)/2.
  const double ca = std::cos(half_angle_deg * kPi / 180.0);
  level.mean_error = std::abs(r.mean_pressure_mpa - p0 * (1 + ca) / 2) / (p0 * (1 + ca) / 2);
  return level;
}

void expect_converges(const std::vector<Level>& levels, const char* what) {
  for (const auto& l : levels)
    std::printf("%s: %5d rings %6zu triangles  peak err %.3e  amplitude err %.3e  mean err %.3e\n",
                what, l.rings, l.triangles, l.peak_error, l.amplitude_error, l.mean_error);
  for (std::size_t i = 0; i < levels.size(); ++i) {
    // Second order: every error stays under the envelope 1/N^2 (N rings, edge ~ R/N). The
    // peak and amplitude errors have discretisation terms of both signs that partly cancel,
    // so they need not fall monotonically; the mean pressure's error does, at rate ~4.
    const double envelope = 1.0 / (levels[i].rings * levels[i].rings);
    EXPECT_LT(levels[i].peak_error, envelope) << what << " at " << levels[i].rings;
    EXPECT_LT(levels[i].amplitude_error, envelope) << what << " at " << levels[i].rings;
    EXPECT_LT(levels[i].mean_error, envelope) << what << " at " << levels[i].rings;
    if (i == 0) continue;
    const double ratio = levels[i - 1].mean_error / levels[i].mean_error;
    const double refinement = static_cast<double>(levels[i].rings) / levels[i - 1].rings;
    EXPECT_GT(ratio, 0.7 * refinement * refinement) << what << " at " << levels[i].rings;
  }
  const Level& fine = levels.back();
  EXPECT_GT(fine.triangles, 18000u);
  EXPECT_LT(fine.peak_error, 0.01) << what;
  EXPECT_LT(fine.amplitude_error, 0.01) << what;
  EXPECT_LT(fine.mean_error, 0.01) << what;
}

TEST(ClosedForm, NormalSpringsHemisphereGivesThreeFOverTwoPiRSquared) {
  const double p0 = 3 * kForce / (2 * kPi * kSocketRadius * kSocketRadius);
  EXPECT_NEAR(p0, 1.4832, 1e-3);  // physics.md's example (1.484 MPa with g = 9.81)
  std::vector<Level> levels;
  for (int rings : {7, 14, 28, 58}) levels.push_back(solve_level(90.0, rings, SpringModel::normal, p0));
  expect_converges(levels, "(a) hemisphere");
}

TEST(ClosedForm, NormalSpringsSixtyDegreeCap) {
  const double ca = 0.5;
  const double p0 = 3 * kForce / (2 * kPi * kSocketRadius * kSocketRadius * (1 - ca * ca * ca));
  std::vector<Level> levels;
  for (int rings : {7, 14, 28, 58}) levels.push_back(solve_level(60.0, rings, SpringModel::normal, p0));
  expect_converges(levels, "(a) 60 deg cap");
}

TEST(ClosedForm, KawaiSpringsHemisphereTranslationOnly) {
  const double nu = 0.45;
  const double ks_over_kn = (1 - 2 * nu) / (2 * (1 - nu));
  EXPECT_NEAR(1 / (1 + 2 * ks_over_kn), 0.846, 1e-3);  // physics.md's factor at nu = 0.45
  EXPECT_NEAR(detail::shear_modulus_mpa(15, nu) / detail::normal_modulus_mpa(15, nu), ks_over_kn,
              1e-14);
  const double p0 = 3 * kForce / (2 * kPi * kSocketRadius * kSocketRadius * (1 + 2 * ks_over_kn));
  std::vector<Level> levels;
  for (int rings : {7, 14, 28, 58}) levels.push_back(solve_level(90.0, rings, SpringModel::kawai, p0));
  expect_converges(levels, "(b) Kawai hemisphere");
}

TEST(ClosedForm, PressureDoesNotDependOnStiffness) {
  // Case (a): p depends on F and geometry only; E and nu change the displacement, not p.
  const JointModel model = test::cap_model_through_mesh_path(kSocketRadius, kHeadRadius, 90, 20, "k");
  MechanicsParams p = test::params_with_load(model, kForce, -Eigen::Vector3d::UnitZ(),
                                             SpringModel::normal, PelvisDofs::translation);
  const ContactResult a = solve_contact(model, p);
  p.youngs_modulus_mpa = 3.0;
  p.poisson_ratio = 0.2;
  const ContactResult b = solve_contact(model, p);
  ASSERT_EQ(a.status, SolveStatus::ok);
  ASSERT_EQ(b.status, SolveStatus::ok);
  EXPECT_NEAR(a.peak_pressure_mpa, b.peak_pressure_mpa, 1e-12 * a.peak_pressure_mpa);
  EXPECT_GT(std::abs(b.displacement[2]) / std::abs(a.displacement[2]), 2.0);
}

// The initial articular gap (contact.initial_gap = "articular", docs/physics.md "The initial
// articular gap"): a cap of radius R and half-angle alpha with the same gap g on every
// triangle and a uniform spring length h, pushed along its axis by F through the head centre,
// translations only, normal springs. The pelvis moves by u along the axis, delta_n = u cos phi,
// contact where u cos phi > g (phi_c = alpha if g <= u cos alpha, else acos(g / u)), and
//   F = 2 pi R^2 kn [u (1 - cos^3 phi_c) / 3 - g (1 - cos^2 phi_c) / 2],
//   peak = kn (u - g), mean = kn [u (1 + cos phi_c) / 2 - g], area = 2 pi R^2 (1 - cos phi_c).
struct GapForm {
  double u, phi_c, peak, mean, area;
};

GapForm gap_closed_form(double half_angle_deg, double kn, double g) {
  const double alpha = half_angle_deg * kPi / 180.0, R = kSocketRadius;
  const auto phi_c = [&](double u) { return g <= u * std::cos(alpha) ? alpha : std::acos(g / u); };
  const auto force = [&](double u) {
    const double c = std::cos(phi_c(u));
    return 2 * kPi * R * R * kn * (u * (1 - c * c * c) / 3 - g * (1 - c * c) / 2);
  };
  // F grows with u once the pole is in contact (u > g); bisect on [max(g, 0), 10 mm].
  double lo = std::max(g, 0.0) + 1e-12, hi = 10.0;
  EXPECT_LT(force(lo), kForce);
  EXPECT_GT(force(hi), kForce);
  for (int i = 0; i < 200; ++i) (force(0.5 * (lo + hi)) < kForce ? lo : hi) = 0.5 * (lo + hi);
  GapForm f;
  f.u = 0.5 * (lo + hi);
  f.phi_c = phi_c(f.u);
  const double c = std::cos(f.phi_c);
  f.peak = kn * (f.u - g);
  f.mean = kn * (f.u * (1 + c) / 2 - g);
  f.area = 2 * kPi * R * R * (1 - c);
  return f;
}

struct GapLevel {
  int rings;
  std::size_t triangles;
  double peak_error, mean_error, area_error, u_error;
};

constexpr double kGapThickness = 4.0;  // mm: the uniform h of the gap cases

GapLevel solve_gap_level(double half_angle_deg, int rings, double gap_mm, GapForm& form) {
  JointModel model = test::cap_model_through_mesh_path(kSocketRadius, kHeadRadius, half_angle_deg, rings, "cf-gap");
  model.surface.initial_gap_mm.assign(model.surface.size(), gap_mm);
  MechanicsParams p = test::params_with_load(model, kForce, -Eigen::Vector3d::UnitZ(), SpringModel::normal,
                                             PelvisDofs::translation);
  p.constant_thickness_mm = kGapThickness;
  p.initial_gap = InitialGap::articular;
  const ContactResult r = solve_contact(model, p);
  EXPECT_EQ(r.status, SolveStatus::ok) << r.message;
  const double kn = detail::normal_modulus_mpa(p.youngs_modulus_mpa, p.poisson_ratio) / kGapThickness;
  form = gap_closed_form(half_angle_deg, kn, gap_mm);
  return GapLevel{rings,
                  model.surface.size(),
                  std::abs(r.peak_pressure_mpa - form.peak) / form.peak,
                  std::abs(r.mean_pressure_mpa - form.mean) / form.mean,
                  std::abs(r.contact_area_mm2 - form.area) / form.area,
                  std::abs(-r.displacement[2] - form.u) / form.u};
}

// Solves rings 7, 14, 28, 58 and checks the errors against `order` (2: every error under
// 1/N^2 and the mean's falling at ~N^2; 1: a contact boundary inside the cap, which whole
// triangles resolve to O(1/N): every error under 2/N), under 1 % at the finest level.
void expect_gap_converges(double half_angle_deg, double gap_mm, int order, bool partial, const char* what) {
  std::vector<GapLevel> levels;
  GapForm form{};
  for (int rings : {7, 14, 28, 58}) levels.push_back(solve_gap_level(half_angle_deg, rings, gap_mm, form));
  std::printf("%s: g %.3f mm, u %.5f mm, phi_c %.2f deg, peak %.4f MPa, mean %.4f MPa, area %.1f mm2\n", what,
              gap_mm, form.u, form.phi_c * 180 / kPi, form.peak, form.mean, form.area);
  for (const auto& l : levels)
    std::printf("%s: %5d rings %6zu triangles  peak err %.3e  mean err %.3e  area err %.3e  u err %.3e\n", what,
                l.rings, l.triangles, l.peak_error, l.mean_error, l.area_error, l.u_error);
  EXPECT_EQ(form.phi_c < half_angle_deg * kPi / 180.0 - 1e-9, partial) << what;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const double n = levels[i].rings;
    const double envelope = order == 2 ? 1.0 / (n * n) : 2.0 / n;
    EXPECT_LT(levels[i].peak_error, envelope) << what << " at " << levels[i].rings;
    EXPECT_LT(levels[i].mean_error, envelope) << what << " at " << levels[i].rings;
    EXPECT_LT(levels[i].area_error, envelope) << what << " at " << levels[i].rings;
    EXPECT_LT(levels[i].u_error, envelope) << what << " at " << levels[i].rings;
    if (i == 0 || order != 2) continue;
    const double ratio = levels[i - 1].mean_error / levels[i].mean_error;
    const double refinement = n / levels[i - 1].rings;
    EXPECT_GT(ratio, 0.7 * refinement * refinement) << what << " at " << levels[i].rings;
  }
  const GapLevel& fine = levels.back();
  EXPECT_GT(fine.triangles, 18000u);
  EXPECT_LT(fine.peak_error, 0.01) << what;
  EXPECT_LT(fine.mean_error, 0.01) << what;
  EXPECT_LT(fine.area_error, 0.01) << what;
}

TEST(ClosedForm, ArticularClearanceOnASixtyDegreeCapContactsAllOfIt) {
  expect_gap_converges(60.0, 0.05, 2, false, "(c) 60 deg cap, clearance");
}

TEST(ClosedForm, ArticularClearanceOnAHemisphereContactsAPolarCap) {
  expect_gap_converges(90.0, 0.05, 1, true, "(c) hemisphere, clearance, partial");
}

TEST(ClosedForm, ArticularOverlapPreCompressesTheWholeCap) {
  expect_gap_converges(60.0, -0.03, 2, false, "(c) 60 deg cap, overlap");
}

// g = 0 on every triangle is the closed contact: case (a)'s answer.
TEST(ClosedForm, ZeroArticularGapIsTheClosedContact) {
  JointModel model = test::cap_model_through_mesh_path(kSocketRadius, kHeadRadius, 60.0, 14, "cf-gap0");
  MechanicsParams p = test::params_with_load(model, kForce, -Eigen::Vector3d::UnitZ(), SpringModel::normal,
                                             PelvisDofs::translation);
  const ContactResult closed = solve_contact(model, p);
  model.surface.initial_gap_mm.assign(model.surface.size(), 0.0);
  p.initial_gap = InitialGap::articular;
  const ContactResult gap = solve_contact(model, p);
  ASSERT_EQ(closed.status, SolveStatus::ok);
  ASSERT_EQ(gap.status, SolveStatus::ok);
  EXPECT_EQ(gap.active, closed.active);
  EXPECT_EQ(gap.iterations, closed.iterations);
  EXPECT_NEAR(gap.peak_pressure_mpa, closed.peak_pressure_mpa, 1e-12 * closed.peak_pressure_mpa);
  EXPECT_NEAR(gap.mean_pressure_mpa, closed.mean_pressure_mpa, 1e-12 * closed.mean_pressure_mpa);
  EXPECT_NEAR(gap.displacement[2], closed.displacement[2], 1e-12 * std::abs(closed.displacement[2]));
  // and both are case (a)'s 60 deg cap: p0 = 3F / (2 pi R^2 (1 - cos^3 a)).
  const double p0 = 3 * kForce / (2 * kPi * kSocketRadius * kSocketRadius * (1 - 0.125));
  EXPECT_NEAR(gap.peak_pressure_mpa, p0, 0.01 * p0);
}

TEST(ClosedForm, CliAnalyzeOnMeshedHemisphereMatchesWithinOnePercent) {
  // The "done when" of the foundation: `coxa analyze` on a meshed hemisphere, normal springs.
  const auto dir = test::scratch_dir("cli-hemisphere");
  const TriangleMesh cap = make_spherical_cap(Eigen::Vector3d::Zero(), kSocketRadius,
                                              Eigen::Vector3d::UnitZ(), 90.0, 58);
  write_stl(cap, dir / "hemisphere.stl");
  ASSERT_EQ(test::run_coxa("prepare --acetabulum " + (dir / "hemisphere.stl").string() +
                           " --head-sphere 0,0,0,21 --mesh-kind bone --side right --out " +
                           (dir / "model.h5").string()),
            0);
  const std::string sets =
      " --set springs.model=normal --set dofs.pelvis=translation --set load.preset=custom"
      " --set load.multiple_of_body_weight=3.3 --set load.body_mass_kg=60"
      " --set 'load.direction=[0, 0, -1]'";
  const auto json = dir / "summary.json";
  ASSERT_EQ(test::run_coxa("analyze " + (dir / "model.h5").string() + " --out " +
                               (dir / "result.h5").string() + sets + " --json",
                           json.string()),
            0);
  std::FILE* f = std::fopen(json.c_str(), "r");
  ASSERT_NE(f, nullptr);
  char buf[8192] = {};
  const std::size_t got = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  const std::string text(buf, got);
  const auto at = text.find("\"peak_pressure_mpa\": ");
  ASSERT_NE(at, std::string::npos) << text;
  const double peak = std::stod(text.substr(at + 21));
  const double p0 = 3 * kForce / (2 * kPi * kSocketRadius * kSocketRadius);
  EXPECT_NEAR(peak, p0, 0.01 * p0) << text;
  EXPECT_TRUE(std::filesystem::exists(dir / "result.h5"));
}

}  // namespace
}  // namespace coxa
