// Invariances and consistency checks of the RBSM contact solve (physics.md sections 1 and 3).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "pose/element_stiffness.hpp"
#include "pose/spring_constants.hpp"
#include "coxa/error.hpp"
#include "reference_contact_solver.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

// The demo's tilted, truncated socket under the seed load: partial contact, pruning active.
JointModel demo_model(int rings = 24) {
  AnalyticHip hip;
  hip.rings = rings;
  return prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{});
}

// The demo socket stretched 15 % laterally: its normals no longer meet in one point.
JointModel ellipsoidal_socket(int rings) { return test::stretched_along_x(demo_model(rings), 1.15); }

MechanicsParams seed_params(const JointModel& model, SpringModel springs = SpringModel::kawai,
                            PelvisDofs dofs = PelvisDofs::all) {
  Config config;
  config.springs.model = springs;
  config.dofs.pelvis = dofs;
  return mechanics_params(config, model);
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

TEST(ContactSolver, SeedLoadOnDemoSocketPrunesAndBalances) {
  const JointModel model = demo_model();
  const ContactResult r = solve_contact(model, seed_params(model));
  ASSERT_EQ(r.status, SolveStatus::ok) << r.message;
  const auto n_active = std::count(r.active.begin(), r.active.end(), 1);
  EXPECT_GT(n_active, 0);
  EXPECT_LT(static_cast<std::size_t>(n_active), model.surface.size());  // some springs pruned
  EXPECT_GT(r.iterations, 1);
  // Equilibrium: the force transmitted to the head equals the load on the pelvis.
  const MechanicsParams p = seed_params(model);
  EXPECT_LT((r.contact_force_n - p.force_n).norm() / p.force_n.norm(), 1e-9);
  EXPECT_LT(r.equilibrium_residual, 1e-9);
  EXPECT_GT(r.peak_pressure_mpa, r.mean_pressure_mpa);
  EXPECT_GT(r.mean_pressure_mpa, 0.0);
}

TEST(ContactSolver, PruningIsConsistent) {
  const JointModel model = demo_model();
  for (PruneUpdate update : {PruneUpdate::reassemble, PruneUpdate::subtract}) {
    MechanicsParams p = seed_params(model);
    p.update = update;
    // An off-axis load makes a smaller, lopsided contact.
    p.force_n = 1500.0 * Eigen::Vector3d(0.7, 0.3, -0.65).normalized();
    const ContactResult r = solve_contact(model, p);
    ASSERT_EQ(r.status, SolveStatus::ok) << r.message;
    const std::vector<double> gap = test::normal_gaps(model, r);
    const double tol = p.contact_tolerance * max_abs(gap);
    std::size_t boundary = 0;
    for (std::size_t e = 0; e < gap.size(); ++e) {
      if (r.active[e]) EXPECT_GE(gap[e], -tol) << "active spring in tension " << e;
      else EXPECT_LE(gap[e], tol) << "inactive spring compressed " << e;
      boundary += std::abs(gap[e]) <= tol && ((r.active[e] && gap[e] < 0) || (!r.active[e] && gap[e] > 0));
      if (!r.active[e]) EXPECT_EQ(r.pressure_mpa[e], 0.0);
    }
    EXPECT_LE(boundary, 3u);  // only a handful of triangles sit on the boundary
  }
  // Without the boundary tolerance this load makes one boundary triangle flip for ever; the
  // cycle is detected and, its violation being tiny, ends with that spring counted ambiguous.
  MechanicsParams strict = seed_params(model);
  strict.force_n = 1500.0 * Eigen::Vector3d(0.7, 0.3, -0.65).normalized();
  strict.contact_tolerance = 0.0;
  const ContactResult s = solve_contact(model, strict);
  EXPECT_EQ(s.status, SolveStatus::ok) << s.message;
  EXPECT_GE(s.ambiguous_springs, 1);
  EXPECT_LE(s.ambiguous_springs, 3);
}

TEST(ContactSolver, SubtractingElementStiffnessEqualsReassembling) {
  const JointModel model = demo_model();
  MechanicsParams p = seed_params(model);
  const ContactResult a = solve_contact(model, p);
  p.update = PruneUpdate::subtract;
  const ContactResult b = solve_contact(model, p);
  ASSERT_EQ(a.status, SolveStatus::ok);
  ASSERT_EQ(b.status, SolveStatus::ok);
  EXPECT_EQ(a.active, b.active);
  EXPECT_EQ(a.iterations, b.iterations);
  for (std::size_t e = 0; e < a.pressure_mpa.size(); ++e)
    EXPECT_NEAR(a.pressure_mpa[e], b.pressure_mpa[e], 1e-10 * a.peak_pressure_mpa);
}

TEST(ContactSolver, ResultDoesNotDependOnReferencePoint) {
  JointModel model = demo_model();
  const MechanicsParams p = seed_params(model);
  const ContactResult a = solve_contact(model, p);
  const Eigen::Vector3d shift(40.0, -30.0, 60.0);  // the "centre of the body" is far away
  model.pelvis_reference_mm = shift;
  const ContactResult b = solve_contact(model, p);
  ASSERT_EQ(a.status, SolveStatus::ok);
  ASSERT_EQ(b.status, SolveStatus::ok);
  EXPECT_EQ(a.active, b.active);
  for (std::size_t e = 0; e < a.pressure_mpa.size(); ++e) {
    EXPECT_NEAR(a.pressure_mpa[e], b.pressure_mpa[e], 1e-9 * a.peak_pressure_mpa);
    EXPECT_NEAR(a.shear_x_mpa[e], b.shear_x_mpa[e], 1e-9 * a.peak_pressure_mpa);
  }
  // The displacement transforms as a rigid motion: u_B = u_A + theta x (B - A), same theta.
  const Eigen::Vector3d th = a.displacement.tail<3>();
  EXPECT_LT((b.displacement.tail<3>() - th).norm(), 1e-9 * th.norm());
  const Eigen::Vector3d u_b = a.displacement.head<3>() + th.cross(shift);
  EXPECT_LT((b.displacement.head<3>() - u_b).norm(), 1e-9 * u_b.norm());
}

TEST(ContactSolver, RigidMotionOfModelAndLoadLeavesPressuresUnchanged) {
  const JointModel model = demo_model();
  const MechanicsParams p = seed_params(model);
  const ContactResult a = solve_contact(model, p);
  const Eigen::Matrix3d q =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(12.0, -7.0, 3.5);
  JointModel moved = model;
  for (auto& v : moved.surface.vertices_mm) v = q * v + t;
  for (auto& n : moved.surface.normal) n = q * n;
  moved.head_center_mm = q * model.head_center_mm + t;
  moved.pelvis_reference_mm = q * model.pelvis_reference_mm + t;
  MechanicsParams pm = p;
  pm.force_n = q * p.force_n;
  pm.force_point_mm = q * p.force_point_mm + t;
  const ContactResult b = solve_contact(moved, pm);
  ASSERT_EQ(b.status, SolveStatus::ok);
  EXPECT_EQ(a.active, b.active);
  for (std::size_t e = 0; e < a.pressure_mpa.size(); ++e)
    EXPECT_NEAR(a.pressure_mpa[e], b.pressure_mpa[e], 1e-9 * a.peak_pressure_mpa);
  EXPECT_LT((b.contact_force_n - q * a.contact_force_n).norm(), 1e-9 * a.contact_force_n.norm());
}

// Strain energy of the springs for a finite rigid motion U = [u, theta] of the pelvis
// (theta as a rotation vector), integrated with the 6-point degree-4 Gauss rule on each
// triangle: independent of the element formula (edge midpoints, linearised kinematics).
double finite_motion_energy(const JointModel& model, const reference::ElementTable& t,
                            const Eigen::Matrix<double, 6, 1>& U) {
  static const double w_a = 0.223381589678011, w_b = 0.109951743655322;
  static const double a1 = 0.445948490915965, a2 = 0.091576213509771;
  const double bary[6][3] = {{a1, a1, 1 - 2 * a1}, {a1, 1 - 2 * a1, a1}, {1 - 2 * a1, a1, a1},
                             {a2, a2, 1 - 2 * a2}, {a2, 1 - 2 * a2, a2}, {1 - 2 * a2, a2, a2}};
  const double w[6] = {w_a, w_a, w_a, w_b, w_b, w_b};
  const Eigen::Vector3d th = U.tail<3>();
  const Eigen::Matrix3d rot =
      th.norm() > 0 ? Eigen::AngleAxisd(th.norm(), th.normalized()).toRotationMatrix()
                    : Eigen::Matrix3d::Identity();
  const JointSurface& s = model.surface;
  double energy = 0;
  for (std::size_t e = 0; e < s.size(); ++e) {
    Eigen::Vector3d t1, t2;
    s.local_frame(e, t1, t2);
    for (int q = 0; q < 6; ++q) {
      const Eigen::Vector3d p = bary[q][0] * s.vertex(e, 0) + bary[q][1] * s.vertex(e, 1) +
                                bary[q][2] * s.vertex(e, 2);
      const Eigen::Vector3d r = p - model.pelvis_reference_mm;
      const Eigen::Vector3d d = U.head<3>() + rot * r - r;
      energy += 0.5 * w[q] * s.area_mm2[e] *
                (t.kn[e] * std::pow(s.normal[e].dot(d), 2) + t.ks[e] * std::pow(t1.dot(d), 2) +
                 t.ks[e] * std::pow(t2.dot(d), 2));
    }
  }
  return energy;
}

TEST(ContactSolver, AssembledStiffnessMatchesFiniteDifferenceOfEnergy) {
  JointModel model = demo_model(6);
  model.pelvis_reference_mm = Eigen::Vector3d(5.0, 20.0, -8.0);  // off-centre G on purpose
  const MechanicsParams p = seed_params(model);
  const reference::ElementTable t = reference::build_element_table(model, p);
  double packed[21] = {};
  for (const auto& ke : t.stiffness)
    for (int i = 0; i < 21; ++i) packed[i] += ke[i];
  double full[36];
  detail::unpack_sym(packed, 6, full);
  // Central second differences of the energy at U = 0 (steps: 1e-3 mm, 1e-4 rad).
  const double h[6] = {1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4};
  double kmax = 0;
  for (double v : full) kmax = std::max(kmax, std::abs(v));
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      auto energy_at = [&](double si, double sj) {
        Eigen::Matrix<double, 6, 1> U = Eigen::Matrix<double, 6, 1>::Zero();
        U[i] += si * h[i];
        U[j] += sj * h[j];
        return finite_motion_energy(model, t, U);
      };
      const double fd = (energy_at(1, 1) - energy_at(1, -1) - energy_at(-1, 1) + energy_at(-1, -1)) /
                        (4 * h[i] * h[j]);
      // Compare in units where rotations are scaled by a length of 25 mm.
      const double scale = (i >= 3 ? 25.0 : 1.0) * (j >= 3 ? 25.0 : 1.0);
      EXPECT_NEAR(full[i * 6 + j] / scale, fd / scale, 1e-6 * kmax) << "K(" << i << "," << j << ")";
    }
}

TEST(ContactSolver, LoadPullingTheJointApartIsAStatus) {
  const JointModel model = test::cap_model_through_mesh_path(25, 21, 90, 10, "apart");
  for (PelvisDofs dofs : {PelvisDofs::translation, PelvisDofs::all}) {
    const MechanicsParams p = test::params_with_load(model, 1000.0, Eigen::Vector3d::UnitZ(),
                                                     SpringModel::kawai, dofs);
    const ContactResult r = solve_contact(model, p);
    EXPECT_EQ(r.status, SolveStatus::no_contact) << r.message;
    EXPECT_FALSE(r.message.empty());
    EXPECT_EQ(std::count(r.active.begin(), r.active.end(), 1), 0);
  }
}

TEST(ContactSolver, NormalSpringsOnSphereWithRotationsFreeReportZeroStiffnessMode) {
  for (int rings : {6, 20, 58}) {
    const JointModel model = test::cap_model_through_mesh_path(25, 21, 90, rings, "zero");
    const MechanicsParams normal_all = test::params_with_load(
        model, 1000.0, -Eigen::Vector3d::UnitZ(), SpringModel::normal, PelvisDofs::all);
    const ContactResult r = solve_contact(model, normal_all);
    EXPECT_EQ(r.status, SolveStatus::zero_stiffness_mode) << rings << " rings: " << r.message;
    EXPECT_LT(r.stiffness_ratio, 1e-9);
    // The same joint is well posed with shear springs, or with rotations held.
    MechanicsParams kawai = normal_all;
    kawai.springs = SpringModel::kawai;
    EXPECT_EQ(solve_contact(model, kawai).status, SolveStatus::ok);
    MechanicsParams translation = normal_all;
    translation.dofs = PelvisDofs::translation;
    EXPECT_EQ(solve_contact(model, translation).status, SolveStatus::ok);
  }
}

TEST(ContactSolver, AsphericalSocketWithNormalSpringsIsSolvable) {
  // An ellipsoidal socket: normals no longer meet in one point, so rotations are resisted.
  const JointModel model = ellipsoidal_socket(16);
  const ContactResult r = solve_contact(model, seed_params(model, SpringModel::normal));
  EXPECT_EQ(r.status, SolveStatus::ok) << r.message;
  EXPECT_GT(r.stiffness_ratio, 1e-6);
  EXPECT_LT(r.equilibrium_residual, 1e-9);
}

TEST(ContactSolver, InvalidParametersAreRejectedWithTheirNames) {
  const JointModel model = demo_model(4);
  MechanicsParams p = seed_params(model);
  p.poisson_ratio = 0.5;
  try {
    solve_contact(model, p);
    FAIL() << "nu = 0.5 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("poisson_ratio"), std::string::npos);
  }
  p = seed_params(model);
  p.constant_thickness_mm = 0.0;
  EXPECT_THROW(solve_contact(model, p), ConfigError);
  p = seed_params(model);
  p.youngs_modulus_mpa = std::nan("");
  EXPECT_THROW(solve_contact(model, p), ConfigError);
}

// One rule, one message: a bad hand-made parameter is refused with the config's own message
// for the key it came from (config_validate.cpp), not a second wording.
TEST(ContactSolver, InvalidParametersGetTheConfigsMessage) {
  const JointModel model = demo_model(4);
  const auto solve_error = [&](const MechanicsParams& p) {
    try {
      solve_contact(model, p);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const auto config_error = [](const Config& c) {
    try {
      validate(c);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  MechanicsParams p = seed_params(model);
  Config c;
  p.poisson_ratio = c.material.poisson_ratio = 0.5;
  EXPECT_NE(config_error(c), "");
  EXPECT_EQ(solve_error(p), config_error(c));
  p = seed_params(model);
  c = Config{};
  p.youngs_modulus_mpa = c.material.youngs_modulus_mpa = 2e4;  // above the config's 10000
  EXPECT_NE(config_error(c), "");
  EXPECT_EQ(solve_error(p), config_error(c));
  p = seed_params(model);
  c = Config{};
  p.max_iterations = c.solver.max_iterations = 0;
  EXPECT_NE(config_error(c), "");
  EXPECT_EQ(solve_error(p), config_error(c));
  // The load is resolved by the config's [load] rule too.
  c = Config{};
  c.load.preset = LoadPreset::custom;
  EXPECT_NE(config_error(c), "");
  try {
    resolve_load(c.load, model);
    ADD_FAILURE() << "custom load without its vector accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), config_error(c));
  }
}

// MechanicsParams' defaults are the config's (one home for each default).
TEST(ContactSolver, DefaultParamsAreTheDefaultConfigs) {
  const JointModel model = demo_model(4);
  ASSERT_FALSE(model.surface.thickness_mm.empty());
  const MechanicsParams d;
  const MechanicsParams m = mechanics_params(Config{}, model);
  EXPECT_EQ(d.youngs_modulus_mpa, m.youngs_modulus_mpa);
  EXPECT_EQ(d.poisson_ratio, m.poisson_ratio);
  EXPECT_EQ(d.constant_thickness_mm, m.constant_thickness_mm);
  EXPECT_EQ(d.min_thickness_mm, m.min_thickness_mm);
  EXPECT_EQ(d.springs, m.springs);
  EXPECT_EQ(d.dofs, m.dofs);
  EXPECT_EQ(d.max_iterations, m.max_iterations);
  EXPECT_EQ(d.update, m.update);
  EXPECT_EQ(d.zero_mode_ratio, m.zero_mode_ratio);
  EXPECT_EQ(d.contact_tolerance, m.contact_tolerance);
}

TEST(ContactSolver, IterationCapIsReported) {
  const JointModel model = demo_model();
  MechanicsParams p = seed_params(model);
  p.max_iterations = 1;  // the seed load needs several passes on this socket
  const ContactResult r = solve_contact(model, p);
  EXPECT_EQ(r.status, SolveStatus::not_converged);
  EXPECT_EQ(r.iterations, 1);
}

TEST(ContactSolver, SpringConstantsFollowTheConfinedLayerFormulas) {
  // physics.md section 2: the factor (1 - nu)/((1 + nu)(1 - 2 nu)).
  EXPECT_NEAR(detail::normal_modulus_mpa(1.0, 0.3), 1.3462, 1e-4);
  EXPECT_NEAR(detail::normal_modulus_mpa(1.0, 0.4), 2.1429, 1e-4);
  EXPECT_NEAR(detail::normal_modulus_mpa(1.0, 0.45), 3.7931, 1e-4);
  EXPECT_NEAR(detail::normal_modulus_mpa(1.0, 0.49), 17.1141, 1e-4);
  EXPECT_NEAR(detail::shear_modulus_mpa(15.0, 0.45), 15.0 / 2.9, 1e-12);
}

}  // namespace
}  // namespace coxa

namespace coxa {
namespace {

// An ellipsoidal socket with normal springs: loads that re-activate springs the first pass
// released, so the add-back path of the active set (and of the "subtract" update) is used.
TEST(ContactSolverReactivation, ReactivatedSpringsAgreeBetweenUpdateRules) {
  const JointModel model = ellipsoidal_socket(16);
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  int reactivating = 0;
  for (int trial = 0; trial < 60 && reactivating < 5; ++trial) {
    Config config;
    config.springs.model = SpringModel::normal;
    MechanicsParams p = mechanics_params(config, model);
    p.force_n = 1500.0 * Eigen::Vector3d(0.4 + 0.3 * g(rng), 0.3 * g(rng), -0.9).normalized();
    const ContactResult a = solve_contact(model, p);
    if (a.status != SolveStatus::ok || a.reactivations == 0) continue;
    p.update = PruneUpdate::subtract;
    const ContactResult b = solve_contact(model, p);
    ASSERT_EQ(b.status, SolveStatus::ok);
    EXPECT_EQ(a.active, b.active);
    for (std::size_t e = 0; e < a.pressure_mpa.size(); ++e)
      EXPECT_NEAR(a.pressure_mpa[e], b.pressure_mpa[e], 1e-7 * a.peak_pressure_mpa);
    const std::vector<double> gap = test::normal_gaps(model, a);
    double scale = 0;
    for (double d : gap) scale = std::max(scale, std::abs(d));
    for (std::size_t e = 0; e < gap.size(); ++e)
      if (!a.active[e]) EXPECT_LE(gap[e], p.contact_tolerance * scale) << e;
    ++reactivating;
  }
  EXPECT_GE(reactivating, 3);
}

}  // namespace
}  // namespace coxa
