// The CUDA sweep against the CPU sweep, pose by pose, on seeded random models, loads and pose
// grids and on a dysplastic phantom: the same status and iterations for every pose, peak and
// mean pressure and contact area within 1e-9 relative (both are FP64 and run the same
// per-pose code), pressure maps within float rounding. Poses whose active set was settled by
// the boundary-tie rule are counted and reported, not failed. A nearly singular final contact
// (a load lifting the pelvis onto a square millimetre of rim) amplifies rounding beyond 1e-9:
// there the bound is 16 times the pose's own rounding sensitivity, measured as the difference
// between the CPU's two formulations (the same sums in another order; the GPU's orders differ
// from both, and its deviation has been seen at 3.75 times that difference), and such poses
// are counted and reported. Without a GPU every test here says so and is skipped.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <random>
#include <string>

#include "coxa/backend.hpp"
#include "coxa/ct_prepare.hpp"
#include "coxa/error.hpp"
#include "coxa/phantom.hpp"
#include "coxa/pose_coverage.hpp"
#include "coxa/pose_grid.hpp"
#include "coxa/sweep.hpp"
#include "geometry/coverage_measures.hpp"
#include "kernel_policies.hpp"
#include "sweep/backend_detail.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

#define SKIP_WITHOUT_GPU()                                                                  \
  if (!cuda_backend_available())                                                            \
  GTEST_SKIP() << "no CUDA backend on this machine (" << cuda_backend_unavailable_reason() \
               << "); the CUDA sweep is checked on a GPU machine"

struct Collected {
  std::vector<PoseOutcome> outcomes;
  std::vector<std::vector<PoseOutcome>> per_case;  // with load cases: each case's outcomes
  std::vector<float> fields;
  std::size_t chunks = 0;
};

Collected run(Backend& backend, const SweepRequest& req) {
  Collected c;
  c.per_case.resize(req.cases.size());
  backend.sweep(req, [&](const SweepChunk& ch) {
    EXPECT_EQ(ch.first_pose, c.outcomes.size());
    c.outcomes.insert(c.outcomes.end(), ch.outcomes.begin(), ch.outcomes.end());
    c.fields.insert(c.fields.end(), ch.pressure_mpa.begin(), ch.pressure_mpa.end());
    EXPECT_EQ(ch.case_outcomes.size(), req.cases.size());
    for (std::size_t k = 0; k < std::min(ch.case_outcomes.size(), c.per_case.size()); ++k)
      c.per_case[k].insert(c.per_case[k].end(), ch.case_outcomes[k].begin(), ch.case_outcomes[k].end());
    ++c.chunks;
  }, {});
  return c;
}

// The bound for one quantity of one pose: 1e-9 relative, or where the pose's system amplifies
// rounding more than that, 16 times the difference between the CPU's two formulations.
// `widened` counts the quantities whose GPU value needed the wider bound.
double bound_of(double batched, double fused, double gpu, int& widened) {
  const double relative = 1e-9 * std::abs(batched), sensitivity = 16.0 * std::abs(batched - fused);
  widened += std::abs(gpu - batched) > relative;
  return std::max(relative, sensitivity);
}

struct Compared {
  int ok = 0, ambiguous = 0, ill_conditioned = 0;
};

// Pose by pose: cpu batched (a), cpu fused (f) and cuda (b).
Compared compare_outcomes(const std::vector<PoseOutcome>& a, const std::vector<PoseOutcome>& f,
                          const std::vector<PoseOutcome>& b, std::size_t poses, const std::string& what) {
  EXPECT_EQ(a.size(), poses) << what;
  EXPECT_EQ(f.size(), poses) << what;
  EXPECT_EQ(b.size(), poses) << what;
  Compared c;
  for (std::size_t i = 0; i < std::min({a.size(), b.size(), f.size()}); ++i) {
    const PoseOutcome &x = a[i], &y = b[i], &z = f[i];
    EXPECT_EQ(x.status, y.status) << what << " pose " << i;
    EXPECT_EQ(x.iterations, y.iterations) << what << " pose " << i;
    EXPECT_EQ(x.status, z.status) << what << " pose " << i << " (cpu fused)";
    c.ambiguous += x.ambiguous_springs > 0 || y.ambiguous_springs > 0;
    if (x.status != SolveStatus::ok || y.status != SolveStatus::ok || z.status != SolveStatus::ok) continue;
    ++c.ok;
    int widened = 0;
    EXPECT_NEAR(y.peak_pressure_mpa, x.peak_pressure_mpa,
                bound_of(x.peak_pressure_mpa, z.peak_pressure_mpa, y.peak_pressure_mpa, widened)) << what << " " << i;
    EXPECT_NEAR(y.mean_pressure_mpa, x.mean_pressure_mpa,
                bound_of(x.mean_pressure_mpa, z.mean_pressure_mpa, y.mean_pressure_mpa, widened)) << what << " " << i;
    EXPECT_NEAR(y.contact_area_mm2, x.contact_area_mm2,
                bound_of(x.contact_area_mm2, z.contact_area_mm2, y.contact_area_mm2, widened)) << what << " " << i;
    c.ill_conditioned += widened > 0;
  }
  return c;
}

// Returns the number of poses compared with status ok (the combined outcome with load cases;
// each case's own outcomes are compared too).
int expect_same(const SweepRequest& req) {
  auto cpu = make_backend("cpu");
  auto gpu = make_backend("cuda");
  SweepRequest fused_req = req;
  fused_req.formulation = "fused";
  const Collected a = run(*cpu, req), f = run(*cpu, fused_req), b = run(*gpu, req);
  const std::size_t poses = req.grid.pose_count();
  const Compared combined = compare_outcomes(a.outcomes, f.outcomes, b.outcomes, poses, "combined");
  int ok = combined.ok, ambiguous = combined.ambiguous, ill_conditioned = combined.ill_conditioned;
  for (std::size_t k = 0; k < req.cases.size(); ++k) {
    const Compared one = compare_outcomes(a.per_case[k], f.per_case[k], b.per_case[k], poses,
                                          "case " + req.cases[k].name);
    EXPECT_LE(4 * one.ill_conditioned, one.ok) << "case " << req.cases[k].name;
    std::printf("[ cuda ] case %s: %d ok, %d compared at their rounding sensitivity\n",
                req.cases[k].name.c_str(), one.ok, one.ill_conditioned);
  }
  if (req.fields) {
    EXPECT_EQ(a.fields.size(), b.fields.size());
    std::size_t bad = 0, first_bad = 0;
    for (std::size_t k = 0; k < std::min(a.fields.size(), b.fields.size()); ++k)
      if (!(std::abs(b.fields[k] - a.fields[k]) <= 1e-6f * std::abs(a.fields[k]) + 1e-9f) && bad++ == 0)
        first_bad = k;
    EXPECT_EQ(bad, 0u) << "first differing pressure value " << first_bad << ": cpu "
                       << a.fields[first_bad] << ", cuda " << b.fields[first_bad];
  }
  // Nearly singular poses are the exception in every case here: were most poses compared at
  // their sensitivity, the comparison would say little (and the CPU pair would disagree).
  EXPECT_LE(4 * ill_conditioned, ok) << "poses compared at their rounding sensitivity";
  std::printf("[ cuda ] %zu poses, %d ok, %d settled by the boundary-tie rule, %d compared at their "
              "rounding sensitivity (beyond 1e-9)\n", poses, ok, ambiguous, ill_conditioned);
  return ok;
}

// Runs fn once per policy of a table (kernel_policies.hpp) with the variable `env` set to its
// name (the backend reads it when it is made), then restores the variable: every kept policy is
// checked, whichever is the default.
template <class Table, class Fn>
void for_each_named(const char* env, const Table& table, Fn fn) {
  const char* before = std::getenv(env);
  const std::string saved = before ? before : "";
  for (const auto& policy : table) {
    SCOPED_TRACE(std::string(env) + "=" + policy.name + " (" + cuda::role_name(policy.role) + ")");
    ::setenv(env, policy.name, 1);
    fn(policy.name);
  }
  if (before)
    ::setenv(env, saved.c_str(), 1);
  else
    ::unsetenv(env);
}

template <class Fn>
void for_each_policy(Fn fn) {
  for_each_named("COXA_CUDA_KERNEL_POLICY", cuda::kKernelPolicies, [&](const char*) { fn(); });
}

// Seeded random sockets, loads, cuts and grids; every trial compared pose by pose. With
// `articular`, each socket also gets a seeded random articular gap (clearance or overlap,
// tilted and rough) and contact.initial_gap = "articular".
void expect_same_on_random_trials(int trials, bool articular = false) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> angle(-30.0, 40.0), comp(-1.0, 1.0), offset(-2.0, 2.0);
  for (int trial = 0; trial < trials; ++trial) {
    AnalyticHip hip;
    hip.rings = 10 + 6 * trial;
    hip.half_angle_deg = 70.0 + 3.0 * trial;
    JointModel model = prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{});
    Config config;
    if (articular) {
      config.contact.initial_gap = InitialGap::articular;
      const double base = 0.1 * comp(rng), tilt = 0.004 * comp(rng), rough = 0.02 * (1 + comp(rng));
      JointSurface& s = model.surface;
      s.initial_gap_mm.resize(s.size());
      for (std::size_t e = 0; e < s.size(); ++e)
        s.initial_gap_mm[e] =
            std::min(base + tilt * (s.centroid(e) - model.head_center_mm).x() + rough * comp(rng), s.thickness_mm[e]);
    }
    config.dofs.pelvis = trial % 3 == 2 ? PelvisDofs::translation : PelvisDofs::all;
    // Normal-only springs on a spherical socket have a free rotation (zero_stiffness_mode), so
    // they get the translation-only pelvis.
    config.springs.model = trial % 3 == 2 ? SpringModel::normal : SpringModel::kawai;
    config.load.preset = LoadPreset::custom;
    config.load.multiple_of_body_weight = 2.0 + trial;
    config.load.direction = Eigen::Vector3d(0.5 * comp(rng), 0.3 * comp(rng), -1.0);
    SweepRequest req;
    req.model = &model;
    Cut cut;
    cut.center_mm = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));  // thickness changes
    if (trial % 2) {  // a plane through the socket: some triangles stay with the pelvis
      cut.shape = CutShape::plane;
      cut.axis = Eigen::Vector3d(comp(rng), comp(rng), 1.0).normalized();
    }
    req.fragment = cut_fragment(model, nullptr, cut);
    req.params = mechanics_params(config, model);
    std::vector<double> anterior, lateral;
    for (int i = 0; i < 9; ++i) anterior.push_back(angle(rng));
    for (int i = 0; i < 7; ++i) lateral.push_back(angle(rng));
    req.grid = PoseGrid::plane(anterior, lateral);
    req.fields = trial % 2 == 0;
    req.chunk_poses = 10;  // several chunks through the two-slot pipeline
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_GT(expect_same(req), 0);
  }
}

TEST(CudaSweep, EqualsCpuOnSeededRandomModelsLoadsAndGrids) {
  SKIP_WITHOUT_GPU();
  expect_same_on_random_trials(6);
}

// Every kernel policy (the per-thread reference, the chosen lockstep kernel, the experimental
// one) against the CPU.
TEST(CudaSweep, EveryKernelPolicyEqualsCpu) {
  SKIP_WITHOUT_GPU();
  for_each_policy([] { expect_same_on_random_trials(3); });
}

// The articular gap (p = k max(0, delta_n - g)) in every kernel policy against the CPU.
TEST(CudaSweep, EveryKernelPolicyEqualsCpuWithTheArticularGap) {
  SKIP_WITHOUT_GPU();
  for_each_policy([] { expect_same_on_random_trials(3, true); });
}

// A load that lifts the pelvis off most of the head: the first pass drops most springs, so the
// sums are rebuilt over the next set and whole tiles leave it (the tiled update's skip rule).
TEST(CudaSweep, EveryPolicyEqualsCpuWhenTheFirstPassDropsMostSprings) {
  SKIP_WITHOUT_GPU();
  AnalyticHip hip;
  hip.rings = 48;
  const JointModel model = prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{});
  Config config;
  config.load.preset = LoadPreset::custom;
  config.load.multiple_of_body_weight = 3.0;
  config.load.direction = Eigen::Vector3d(0.0, 0.0, 1.0);
  SweepRequest req;
  req.model = &model;
  Cut cut;
  cut.center_mm = Eigen::Vector3d(0.6, -0.4, 0.3);
  req.fragment = cut_fragment(model, nullptr, cut);
  req.params = mechanics_params(config, model);
  req.grid = PoseGrid::plane({-20, -5, 10, 25}, {-15, 0, 15, 30});
  for_each_policy([&] { EXPECT_GT(expect_same(req), 8); });
}

TEST(CudaSweep, EqualsCpuOnADysplasticPhantomWithAMovedFragment) {
  SKIP_WITHOUT_GPU();
  PhantomSpec spec;
  spec.lce_deg = 10.0;
  spec.nx = spec.ny = 176;
  spec.nz = 150;
  const HuVolume ct = make_phantom(spec);
  // The phantom's ground-truth labels: this executable does not link the segmentation.
  LabelVolume labels = make_phantom_labels(spec);
  const JointModel model = prepare_from_ct(ct, labels, Side::right, JointSurfaceConfig{});
  SweepRequest req;
  req.model = &model;
  req.fragment = cut_fragment(model, &labels, cut_from_config(OsteotomyConfig{}, model));
  req.params = mechanics_params(Config{}, model);
  req.grid = PoseGrid::plane(grid_values(GridRange{-10, 40, 5}), grid_values(GridRange{-10, 40, 5}));
  req.fields = true;
  EXPECT_GT(expect_same(req), 60);
}

// The whole correction on the device: a grid over all six motions (rotations about the three
// axes and the three translations) with three load cases, every policy against the CPU; each
// case's outcomes and the combined worst case compared pose by pose.
TEST(CudaSweep, EveryPolicyEqualsCpuOnASixMotionGridWithThreeLoadCases) {
  SKIP_WITHOUT_GPU();
  AnalyticHip hip;
  hip.rings = 24;
  const JointModel model = prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{});
  SweepRequest req;
  req.model = &model;
  Cut cut;
  cut.center_mm = Eigen::Vector3d(0.4, -0.3, 0.2);
  req.fragment = cut_fragment(model, nullptr, cut);
  req.params = mechanics_params(Config{}, model);
  const Eigen::Vector3d directions[] = {{-0.3, 0.0, -1.0}, {0.3, -0.3, -1.0}, {0.0, 0.35, -1.0}};
  const double body_weights[] = {2.5, 3.0, 2.0};
  for (int k = 0; k < 3; ++k) {
    Config config;
    config.load.preset = LoadPreset::custom;
    config.load.multiple_of_body_weight = body_weights[k];
    config.load.direction = directions[k];
    LoadCaseParams c;
    c.name = "case" + std::to_string(k);
    c.weight = 1.0 + k;
    c.params = mechanics_params(config, model);
    req.cases.push_back(c);
  }
  req.grid = PoseGrid({{Motion::anterior_deg, {-10, 15}}, {Motion::lateral_deg, {0, 20}},
                       {Motion::axial_deg, {-8, 6}},     {Motion::medial_mm, {0, 3}},
                       {Motion::distal_mm, {0, 2}},      {Motion::anterior_mm, {-2, 2}}});
  req.chunk_poses = 20;  // several chunks through the two-slot pipeline
  for (LoadObjective objective : {LoadObjective::worst, LoadObjective::weighted_mean}) {
    req.objective = objective;
    for_each_policy([&] { EXPECT_GT(expect_same(req), 16); });
  }
}

// Coverage per pose from the device (kernels/coverage_device.cu: the shared per-pose code of
// src/pose/pose_coverage_view.hpp on each GPU thread) against the host's PoseCoverage::at, pose
// by pose, on the dysplastic phantom over rotations and translations (the map-back's shell
// branch) and centred poses. The driver must not call the host's coverage for those poses
// (counted). Tolerances (docs/gpu.md, "Coverage on the device"): the device's FMA contraction,
// sin/cos and atan2 may differ from the host's in the last bits, which can move a lookup that
// falls on a bin boundary to the neighbouring bin: then an edge angle moves by one scan step
// (LCE, ACE: one centre_edge_step_deg), a percentage by one area cell's weight, and the measures
// built from the rim points (Tonnis, version, extrusion index) by what one step of the edge or one
// bin of depth moves them (bounded here by 1 degree and 1 %). Everything else is equal to 1e-9.
// The dysplastic CT phantom with its fragment and coverage maps, and a sweep request over a
// 5-motion grid that measures coverage on the device (and counts the host's coverage calls).
struct CoveragePhantom {
  PhantomSpec spec = [] {
    PhantomSpec p;
    p.lce_deg = 10.0;
    p.nx = p.ny = 176;
    p.nz = 150;
    return p;
  }();
  HuVolume ct = make_phantom(spec);
  LabelVolume labels = make_phantom_labels(spec);  // this executable does not link the segmentation
  JointModel model = prepare_from_ct(ct, labels, Side::right, JointSurfaceConfig{});
  Fragment fragment = cut_fragment(model, &labels, cut_from_config(OsteotomyConfig{}, model));
  PoseCoverage maps{model, labels, fragment, JointSurfaceConfig{}};
  std::atomic<int> host_calls{0};

  SweepRequest request() {
    SweepRequest req;
    req.model = &model;
    req.fragment = fragment;
    req.params = mechanics_params(Config{}, model);
    req.coverage = [this](const Pose& p) {
      ++host_calls;
      return maps.at(p);
    };
    req.device_coverage = &maps;
    req.grid = PoseGrid({{Motion::anterior_deg, {-10, 0, 12}}, {Motion::lateral_deg, {-5, 10, 25, 35}},
                         {Motion::axial_deg, {-6, 0, 7}}, {Motion::medial_mm, {0, 2.5}},
                         {Motion::distal_mm, {-1.5, 0}}});
    req.chunk_poses = 50;  // several chunks through the two-slot pipeline
    return req;
  }
};

TEST(CudaSweep, CoverageFromTheDeviceEqualsTheHostsPoseByPose) {
  SKIP_WITHOUT_GPU();
  CoveragePhantom ph;
  const PoseCoverage& maps = ph.maps;
  std::atomic<int>& host_calls = ph.host_calls;
  const SweepRequest req = ph.request();
  const std::size_t poses = req.grid.pose_count();
  const detail::CoverageGrid& g = detail::coverage_grid();
  double max_cell = 0;
  for (std::size_t e = 0; e < g.size(); ++e) max_cell = std::max(max_cell, g.w_head[e] / g.total_head);
  for (std::size_t e = 0; e < g.size(); ++e)
    max_cell = std::max({max_cell, g.w_anterior[e] / g.total_anterior, g.w_posterior[e] / g.total_posterior});
  const double step = detail::centre_edge_step_deg + 1e-9, cell_pct = 100.0 * max_cell + 1e-9;
  const char* names[] = {"lce", "ace", "acetabular index", "head coverage", "extrusion index",
                         "anterior wall", "posterior wall", "version"};
  const double bounds[] = {step, step, 1.0, cell_pct, 1.0, cell_pct, cell_pct, 1.0};
  std::vector<Coverage> host(poses);
  for (std::size_t i = 0; i < poses; ++i) host[i] = maps.at(req.grid.pose_at(i));
  std::vector<std::vector<Coverage>> by_policy;
  for_each_named("COXA_CUDA_COVERAGE_POLICY", cuda::kCoveragePolicies, [&](const char* policy) {
    host_calls = 0;
    auto gpu = make_backend("cuda");
    const Collected b = run(*gpu, req);
    EXPECT_EQ(host_calls.load(), 0) << "the driver measured coverage on the host";
    ASSERT_EQ(b.outcomes.size(), poses);
    double worst[8] = {0};
    int differing = 0;
    std::vector<Coverage>& mine = by_policy.emplace_back();
    for (std::size_t i = 0; i < poses; ++i) {
      const Coverage& h = host[i];
      const Coverage d = b.outcomes[i].coverage;
      mine.push_back(d);
      const double x[] = {h.lce_deg, h.ace_deg, h.acetabular_index_deg, h.head_coverage_pct,
                          h.extrusion_index_pct, h.anterior_wall_pct, h.posterior_wall_pct, h.acetabular_version_deg};
      const double y[] = {d.lce_deg, d.ace_deg, d.acetabular_index_deg, d.head_coverage_pct,
                          d.extrusion_index_pct, d.anterior_wall_pct, d.posterior_wall_pct, d.acetabular_version_deg};
      bool differs = false;
      for (int k = 0; k < 8; ++k) {
        EXPECT_EQ(std::isnan(x[k]), std::isnan(y[k])) << names[k] << " pose " << i;
        if (std::isnan(x[k]) || std::isnan(y[k])) continue;
        const double e = std::abs(x[k] - y[k]);
        worst[k] = std::max(worst[k], e);
        differs = differs || e > 1e-9;
        EXPECT_LE(e, bounds[k]) << names[k] << " pose " << i << ": host " << x[k] << ", device " << y[k];
      }
      differing += differs;
    }
    // A bin flip is a last-bits event at a bin boundary: most poses agree on every measure.
    EXPECT_LE(10 * differing, static_cast<int>(poses)) << "poses whose device coverage differs beyond 1e-9";
    std::printf("[ cuda ] coverage policy %s: %zu poses from the device, %d differ from the host beyond 1e-9; "
                "largest differences lce %.3g ace %.3g AI %.3g head %.3g EI %.3g anterior %.3g posterior %.3g "
                "version %.3g\n",
                policy, poses, differing, worst[0], worst[1], worst[2], worst[3], worst[4], worst[5], worst[6],
                worst[7]);
  });
  // The policies against each other (the same shared code, compiled into two kernels): reported.
  if (by_policy.size() == 2) {
    int same = 0;
    for (std::size_t i = 0; i < poses; ++i) {
      const Coverage &a = by_policy[0][i], &b = by_policy[1][i];
      same += std::memcmp(&a, &b, sizeof(Coverage)) == 0;
    }
    std::printf("[ cuda ] coverage policies %s and %s: %d of %zu poses equal to the bit\n",
                cuda::kCoveragePolicies[0].name, cuda::kCoveragePolicies[1].name, same, poses);
  }
}

// Several GPUs (deliver 6), run on one: each chunk split over three parts of GPU 0 (uneven
// shares: 17, 17 and 16 of a 50-pose chunk; the last chunk shorter) gives what one part gives,
// to the bit - status, passes, totals, device coverage and pressure maps - because every pose is
// solved alone whatever its block-mates (a block's shared passes skip only tiles no pose needs).
TEST(CudaSweep, ChunksSplitOverSeveralPartsEqualOnePart) {
  SKIP_WITHOUT_GPU();
  CoveragePhantom ph;
  SweepRequest req = ph.request();
  req.fields = true;  // the maps keep the 50-pose chunks (without them a GPU chunk is 131,072 poses)
  const std::size_t poses = req.grid.pose_count(), m = ph.model.surface.size();
  auto one = detail::make_cuda_backend_on(0, {0});
  auto three = detail::make_cuda_backend_on(0, {0, 0, 0});
  EXPECT_NE(three->device().find("3 x "), std::string::npos) << three->device();
  const Collected a = run(*one, req), b = run(*three, req);
  EXPECT_EQ(ph.host_calls.load(), 0) << "the driver measured coverage on the host";
  ASSERT_EQ(a.outcomes.size(), poses);
  ASSERT_EQ(b.outcomes.size(), poses);
  ASSERT_EQ(a.fields.size(), poses * m);
  ASSERT_EQ(b.fields.size(), poses * m);
  EXPECT_GT(a.chunks, 2u);
  int solved = 0;
  for (std::size_t i = 0; i < poses; ++i) {
    const PoseOutcome &x = a.outcomes[i], &y = b.outcomes[i];
    EXPECT_EQ(x.status, y.status) << "pose " << i;
    EXPECT_EQ(x.iterations, y.iterations) << "pose " << i;
    solved += x.status == SolveStatus::ok;
    // Bitwise (NaN where a pose failed or a measure is undefined: memcmp, not ==).
    EXPECT_EQ(std::memcmp(&x.peak_pressure_mpa, &y.peak_pressure_mpa, sizeof(double)), 0) << "pose " << i;
    EXPECT_EQ(std::memcmp(&x.mean_pressure_mpa, &y.mean_pressure_mpa, sizeof(double)), 0) << "pose " << i;
    EXPECT_EQ(std::memcmp(&x.contact_area_mm2, &y.contact_area_mm2, sizeof(double)), 0) << "pose " << i;
    EXPECT_EQ(std::memcmp(&x.coverage, &y.coverage, sizeof(Coverage)), 0) << "pose " << i;
  }
  EXPECT_GT(solved, static_cast<int>(poses) / 2);
  EXPECT_EQ(std::memcmp(a.fields.data(), b.fields.data(), a.fields.size() * sizeof(float)), 0);
  EXPECT_THROW(detail::make_cuda_backend_on(0, {}), ConfigError);
  EXPECT_THROW(detail::make_cuda_backend_on(0, {0, 1 << 20}), ConfigError);
}

TEST(CudaSweep, AutoPicksTheGpuAndSaysSo) {
  SKIP_WITHOUT_GPU();
  auto backend = make_backend("auto");
  EXPECT_EQ(backend->name(), "cuda");
  EXPECT_NE(backend->device().find("sm_"), std::string::npos) << backend->device();
}

}  // namespace
}  // namespace coxa
