// solve_contact (the shared per-pose code of src/pose/pose_loop.hpp, run on the
// host) against the direct Eigen solve it replaced (tests/reference_contact_solver.cpp), on
// seeded random models, loads, spring models, DOFs, thicknesses, reference points and update
// rules: the same status, active set, iterations, reactivations and ambiguous springs, and the
// pressures, shears, displacement and force to round-off (kRel of the largest value).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <cstdio>
#include <memory>
#include <random>
#include <sstream>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "coxa/error.hpp"
#include "pose/sweep_tables.hpp"
#include "reference_contact_solver.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

// Round-off: the two solves add the same terms in different groupings (w_e Khat_e against
// K_e(kn/h), moved sums against sums rebuilt from scratch, b . U against n . (u + theta x r)).
constexpr double kRel = 1e-9;

// The analytic socket, stretched along x unless stretch_x is 1 (test::stretched_along_x).
JointModel socket_model(int rings, double stretch_x) {
  AnalyticHip hip;
  hip.rings = rings;
  JointModel model = prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{});
  return stretch_x == 1.0 ? model : test::stretched_along_x(std::move(model), stretch_x);
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// Compares one solve with the oracle's; returns the status (for the coverage count).
SolveStatus expect_equivalent(const JointModel& model, const MechanicsParams& p, const std::string& what) {
  SCOPED_TRACE(what);
  const ContactResult a = solve_contact(model, p);
  const ContactResult b = reference::solve_contact(model, p);
  EXPECT_EQ(to_string(a.status), to_string(b.status)) << a.message << " | " << b.message;
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.reactivations, b.reactivations);
  EXPECT_EQ(a.ambiguous_springs, b.ambiguous_springs);
  EXPECT_EQ(a.active, b.active);
  EXPECT_EQ(a.message.empty(), b.message.empty());
  if (a.status != SolveStatus::zero_stiffness_mode) {
    EXPECT_EQ(a.message, b.message);
  }
  // The zero-mode ratio: relative where it is well above round-off, absolute at a zero mode
  // (there both are round-off, ~1e-11, far below any solver.zero_mode_ratio that decides).
  EXPECT_NEAR(a.stiffness_ratio, b.stiffness_ratio, 1e-7 * std::abs(b.stiffness_ratio) + 1e-10);
  const double peak = std::max(max_abs(b.pressure_mpa), 1e-300);
  for (std::size_t e = 0; e < b.pressure_mpa.size(); ++e) {
    EXPECT_NEAR(a.pressure_mpa[e], b.pressure_mpa[e], kRel * peak) << e;
    EXPECT_NEAR(a.shear_x_mpa[e], b.shear_x_mpa[e], kRel * peak) << e;
    EXPECT_NEAR(a.shear_y_mpa[e], b.shear_y_mpa[e], kRel * peak) << e;
  }
  EXPECT_NEAR(a.peak_pressure_mpa, b.peak_pressure_mpa, kRel * b.peak_pressure_mpa);
  EXPECT_NEAR(a.mean_pressure_mpa, b.mean_pressure_mpa, kRel * b.mean_pressure_mpa);
  EXPECT_NEAR(a.contact_area_mm2, b.contact_area_mm2, kRel * b.contact_area_mm2);
  const double u = b.displacement.norm();
  EXPECT_LE((a.displacement - b.displacement).norm(), kRel * u);
  EXPECT_LE((a.contact_force_n - b.contact_force_n).norm(), kRel * p.force_n.norm());
  EXPECT_NEAR(a.equilibrium_residual, b.equilibrium_residual, 1e-9);
  return b.status;
}

TEST(SolverEquivalence, RandomLoadsModelsAndParametersMatchTheDirectSolve) {
  const std::vector<std::pair<std::string, JointModel>> models = {
      {"socket 12", socket_model(12, 1.0)},
      {"socket 24", socket_model(24, 1.0)},
      {"ellipsoidal 16", socket_model(16, 1.15)},
      {"cap", test::cap_model_through_mesh_path(26.0, 25.0, 60.0, 9, "equivalence")},
  };
  std::mt19937 rng(20261219);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::map<SolveStatus, int> seen;
  int reactivating = 0, ambiguous = 0;
  for (const auto& [name, model] : models)
    for (int trial = 0; trial < 24; ++trial) {
      MechanicsParams p;
      p.springs = u01(rng) < 0.5 ? SpringModel::kawai : SpringModel::normal;
      p.dofs = u01(rng) < 0.7 ? PelvisDofs::all : PelvisDofs::translation;
      p.update = u01(rng) < 0.5 ? PruneUpdate::reassemble : PruneUpdate::subtract;
      p.youngs_modulus_mpa = 5.0 + 20.0 * u01(rng);
      p.poisson_ratio = 0.3 + 0.18 * u01(rng);
      if (u01(rng) < 0.25) p.constant_thickness_mm = 0.8 + 2.0 * u01(rng);
      p.min_thickness_mm = 0.3 + 0.7 * u01(rng);
      // Mostly compressive loads (roughly along -z, the socket's pole), some pulling apart.
      const Eigen::Vector3d dir(0.5 * g(rng), 0.5 * g(rng), u01(rng) < 0.1 ? 1.0 : -1.0);
      p.force_n = (300.0 + 2500.0 * u01(rng)) * dir.normalized();
      p.force_point_mm = model.head_center_mm + Eigen::Vector3d(g(rng), g(rng), g(rng));
      p.contact_tolerance = u01(rng) < 0.25 ? 0.0 : 1e-4;  // 0: boundary ties, ambiguity
      if (u01(rng) < 0.1) p.max_iterations = 1 + static_cast<int>(3 * u01(rng));
      JointModel m = model;
      m.pelvis_reference_mm = Eigen::Vector3d(20.0 * g(rng), 20.0 * g(rng), 20.0 * g(rng));
      const std::string what = name + " trial " + std::to_string(trial);
      ++seen[expect_equivalent(m, p, what)];
      const ContactResult r = solve_contact(m, p);
      reactivating += r.reactivations > 0;
      ambiguous += r.ambiguous_springs > 0;
    }
  // The random draws reach the paths that differ most between the implementations (the
  // statuses of degenerate contacts are drawn in the next test).
  EXPECT_GT(seen[SolveStatus::ok], 40);
  EXPECT_GT(seen[SolveStatus::not_converged], 0);
  EXPECT_GT(reactivating, 0);
  EXPECT_GT(ambiguous, 0);
}

// `model` with a seeded random articular gap per triangle (contact.initial_gap = "articular"):
// a smooth part (offset + tilt across the socket, so the first contact is off centre) and a
// rough part, each of either sign, kept <= the thickness as validate_joint_model requires.
JointModel with_random_gap(JointModel model, std::mt19937& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double offset = -0.06 + 0.16 * u01(rng), tilt = 0.004 * (2 * u01(rng) - 1), rough = 0.03 * u01(rng);
  JointSurface& s = model.surface;
  s.initial_gap_mm.resize(s.size());
  for (std::size_t e = 0; e < s.size(); ++e) {
    const double g = offset + tilt * (s.centroid(e) - model.head_center_mm).x() + rough * (2 * u01(rng) - 1);
    s.initial_gap_mm[e] = std::min(g, s.thickness_mm[e]);
  }
  return model;
}

// The articular gap (p = k max(0, delta_n - g)) against the oracle's independent gap (the
// model's g directly, the load sum kn A g b rebuilt every pass): seeded random gaps, loads,
// spring models, DOFs, thicknesses, reference points and update rules.
TEST(SolverEquivalence, RandomArticularGapsMatchTheDirectSolve) {
  const std::vector<std::pair<std::string, JointModel>> models = {
      {"socket 12", socket_model(12, 1.0)},
      {"ellipsoidal 16", socket_model(16, 1.15)},
      {"cap", test::cap_model_through_mesh_path(26.0, 25.0, 60.0, 9, "equivalence-gap")},
  };
  std::mt19937 rng(20260611);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::map<SolveStatus, int> seen;
  int partial = 0, overlap = 0, reactivating = 0;
  for (const auto& [name, model] : models)
    for (int trial = 0; trial < 16; ++trial) {
      MechanicsParams p;
      p.initial_gap = InitialGap::articular;
      p.springs = u01(rng) < 0.5 ? SpringModel::kawai : SpringModel::normal;
      p.dofs = u01(rng) < 0.7 ? PelvisDofs::all : PelvisDofs::translation;
      p.update = u01(rng) < 0.5 ? PruneUpdate::reassemble : PruneUpdate::subtract;
      p.youngs_modulus_mpa = 5.0 + 20.0 * u01(rng);
      p.poisson_ratio = 0.3 + 0.18 * u01(rng);
      if (u01(rng) < 0.25) p.constant_thickness_mm = 0.8 + 2.0 * u01(rng);
      p.min_thickness_mm = 0.3 + 0.7 * u01(rng);
      const Eigen::Vector3d dir(0.5 * g(rng), 0.5 * g(rng), u01(rng) < 0.1 ? 1.0 : -1.0);
      p.force_n = (300.0 + 2500.0 * u01(rng)) * dir.normalized();
      p.force_point_mm = model.head_center_mm + Eigen::Vector3d(g(rng), g(rng), g(rng));
      p.contact_tolerance = u01(rng) < 0.25 ? 0.0 : 1e-4;
      JointModel m = with_random_gap(model, rng);
      m.pelvis_reference_mm = Eigen::Vector3d(20.0 * g(rng), 20.0 * g(rng), 20.0 * g(rng));
      const SolveStatus status = expect_equivalent(m, p, name + " gap trial " + std::to_string(trial));
      ++seen[status];
      if (status != SolveStatus::ok) continue;
      const ContactResult r = solve_contact(m, p);
      partial += std::count(r.active.begin(), r.active.end(), 0) > 0;
      overlap += *std::min_element(m.surface.initial_gap_mm.begin(), m.surface.initial_gap_mm.end()) < 0;
      reactivating += r.reactivations > 0;
      // The gap changes the answer: the closed contact is another one.
      MechanicsParams closed = p;
      closed.initial_gap = InitialGap::closed;
      const ContactResult c = solve_contact(m, closed);
      if (c.status == SolveStatus::ok)
        EXPECT_GT(std::abs(c.peak_pressure_mpa - r.peak_pressure_mpa), 1e-6 * r.peak_pressure_mpa);
    }
  std::printf("articular gap: %d ok of 48, %d partial, %d with overlap, %d reactivating\n",
              seen[SolveStatus::ok], partial, overlap, reactivating);
  EXPECT_GT(seen[SolveStatus::ok], 20);  // the rest: zero-stiffness modes, separations, the iteration cap
  EXPECT_GT(partial, 10);
  EXPECT_GT(overlap, 5);
  EXPECT_GT(reactivating, 0);
}

// With every gap 0 the articular option is the closed one: the same set, iterations and
// pressures to round-off (the gap at the unmoved pose is h0 + (radial - radial0) - h0, a few
// 1e-15 mm from 0, so not bit for bit).
TEST(SolverEquivalence, ZeroArticularGapIsTheClosedContact) {
  JointModel m = socket_model(12, 1.0);
  m.surface.initial_gap_mm.assign(m.surface.size(), 0.0);
  MechanicsParams p;
  p.force_n = 1500.0 * Eigen::Vector3d(0.2, -0.1, -1.0).normalized();
  p.force_point_mm = m.head_center_mm;
  const ContactResult closed = solve_contact(m, p);
  p.initial_gap = InitialGap::articular;
  const ContactResult gap = solve_contact(m, p);
  ASSERT_EQ(closed.status, SolveStatus::ok);
  ASSERT_EQ(gap.status, SolveStatus::ok);
  EXPECT_EQ(gap.active, closed.active);
  EXPECT_EQ(gap.iterations, closed.iterations);
  EXPECT_GT(std::count(closed.active.begin(), closed.active.end(), 0), 0);  // a real pruning
  for (std::size_t e = 0; e < m.surface.size(); ++e)
    EXPECT_NEAR(gap.pressure_mpa[e], closed.pressure_mpa[e], 1e-12 * closed.peak_pressure_mpa) << e;
  EXPECT_LE((gap.displacement - closed.displacement).norm(), 1e-12 * closed.displacement.norm());
}

// "articular" on a model without a measured gap is an input error naming the key.
TEST(SolverEquivalence, ArticularGapNeedsAMeasuredGap) {
  const JointModel m = socket_model(6, 1.0);
  ASSERT_TRUE(m.surface.initial_gap_mm.empty());
  MechanicsParams p;
  p.force_n = Eigen::Vector3d(0, 0, -1000);
  p.initial_gap = InitialGap::articular;
  try {
    solve_contact(m, p);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("contact.initial_gap"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no measured articular gap"), std::string::npos) << e.what();
  }
  Config config;
  config.contact.initial_gap = InitialGap::articular;
  EXPECT_THROW(mechanics_params(config, m), InputError);
}

TEST(SolverEquivalence, StatusesOfDegenerateContactsMatchTheDirectSolve) {
  for (int rings : {6, 20}) {
    const JointModel cap = test::cap_model_through_mesh_path(25, 21, 90, rings, "equiv-zero");
    MechanicsParams p = test::params_with_load(cap, 1000.0, -Eigen::Vector3d::UnitZ(),
                                               SpringModel::normal, PelvisDofs::all);
    EXPECT_EQ(expect_equivalent(cap, p, "normal springs on a sphere"), SolveStatus::zero_stiffness_mode);
    p.springs = SpringModel::kawai;
    EXPECT_EQ(expect_equivalent(cap, p, "kawai on a sphere"), SolveStatus::ok);
    p.force_n = -p.force_n;
    EXPECT_EQ(expect_equivalent(cap, p, "pulled apart"), SolveStatus::no_contact);
  }
  JointModel empty = socket_model(6, 1.0);
  empty.surface = JointSurface{};
  MechanicsParams p;
  p.force_n = Eigen::Vector3d(0, 0, -1000);
  EXPECT_EQ(expect_equivalent(empty, p, "no triangles"), SolveStatus::no_springs);
}

// Whether the oracle's solve fell back to one change per pass after a cycle (its trace log
// says single=true on the passes after the switch).
bool oracle_fell_back(const JointModel& model, const MechanicsParams& p) {
  std::ostringstream log;
  auto logger = std::make_shared<spdlog::logger>("oracle", std::make_shared<spdlog::sinks::ostream_sink_st>(log));
  logger->set_level(spdlog::level::trace);
  const auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  reference::solve_contact(model, p);
  spdlog::set_default_logger(previous);
  return log.str().find("single=true") != std::string::npos;
}

// Loads for which the all-at-once update cycles with large violations, so both solves go on
// changing one spring per pass: found among seeded loads on coarse, stretched sockets.
TEST(SolverEquivalence, SingleChangeFallbackMatchesTheDirectSolve) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int fallback = 0, tried = 0;
  for (int rings : {6, 8, 10})
    for (double stretch : {1.0, 1.3}) {
      const JointModel model = socket_model(rings, stretch);
      for (int trial = 0; trial < 40; ++trial, ++tried) {
        MechanicsParams p;
        p.springs = u01(rng) < 0.5 ? SpringModel::normal : SpringModel::kawai;
        p.dofs = u01(rng) < 0.5 ? PelvisDofs::all : PelvisDofs::translation;
        p.force_n = 1500.0 * Eigen::Vector3d(g(rng), g(rng), -1.0).normalized();
        p.force_point_mm = model.head_center_mm + 3.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
        p.contact_tolerance = u01(rng) < 0.5 ? 0.0 : 1e-4;
        if (!oracle_fell_back(model, p)) continue;
        expect_equivalent(model, p, "rings " + std::to_string(rings) + " trial " + std::to_string(trial));
        ++fallback;
      }
    }
  std::printf("single-change fallback in %d of %d seeded solves\n", fallback, tried);
  EXPECT_GT(fallback, 0);
}

// The sums the shared code starts from are the direct solve's assembled K: w_e Khat_e (h = 1,
// about o) summed over the unmoved model's triangles equals sum K_e (kn/h, about G = o).
TEST(SolverEquivalence, TableStiffnessEqualsTheElementTable) {
  const JointModel model = socket_model(10, 1.0);
  MechanicsParams p;
  p.min_thickness_mm = 0.7;
  const reference::ElementTable et = reference::build_element_table(model, p);
  Fragment fixed;
  fixed.cut.center_mm = model.pelvis_reference_mm;
  fixed.triangle_moves.assign(model.surface.size(), 0);
  const SweepTables t = build_sweep_tables(model, fixed, p, JointSurfaceConfig{});
  const detail::PoseTablesView v = t.view();
  double k_direct[21] = {}, k_tables[21] = {}, kmax = 0;
  for (std::size_t e = 0; e < model.surface.size(); ++e) {
    const double w = detail::weight_of_gap(v, model.surface.thickness_mm[e]);
    for (int i = 0; i < 21; ++i) {
      k_direct[i] += et.stiffness[e][i];
      k_tables[i] += w * v.k_hat[e * v.k_row_stride + i];
    }
    EXPECT_NEAR(v.kn_h * w, et.kn[e], 1e-12 * et.kn[e]);
    EXPECT_NEAR(t.ks_h * w, et.ks[e], 1e-12 * et.ks[e]);
  }
  for (double x : k_direct) kmax = std::max(kmax, std::abs(x));
  for (int i = 0; i < 21; ++i) EXPECT_NEAR(k_tables[i], k_direct[i], 1e-12 * kmax) << i;
}

}  // namespace
}  // namespace coxa
