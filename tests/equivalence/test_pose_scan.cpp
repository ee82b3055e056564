// The one-scan decision of an active-set pass (detail::loop_scan, what a GPU thread runs)
// against the two-pass decision with cached strains (what the CPU's batched path runs), pose
// by pose, in both of the scan's regimes: no strain near zero (the scan decides alone) and
// strains within the tolerance (the exact decision pass runs again).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "coxa/prepare.hpp"
#include "pose/sweep_tables.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

struct Counts {
  int poses = 0, ok = 0, passes = 0, rescans = 0, reverts = 0;
};

// Solves each pose twice through the shared per-pose code and expects the same answer.
Counts compare_paths(const SweepTables& tables, const std::vector<Pose>& poses, int tile_rows) {
  const detail::PoseTablesView v = tables.view();
  const std::size_t words = static_cast<std::size_t>(detail::bit_words(v.n));
  std::vector<std::uint32_t> bits_a(3 * words), bits_b(3 * words);
  std::vector<double> w(static_cast<std::size_t>(v.n)), delta(static_cast<std::size_t>(v.n));
  std::vector<float> field_a(static_cast<std::size_t>(v.n)), field_b(static_cast<std::size_t>(v.n));
  Counts counts;
  for (const Pose& pose : poses) {
    double r[9], t[3];
    pose_transform(pose, r, t);
    const detail::PoseFrame f = detail::make_pose_frame(v, r, t);
    const detail::PoseBits a{bits_a.data(), bits_a.data() + words, bits_a.data() + 2 * words, 1};
    const detail::PoseBits b{bits_b.data(), bits_b.data() + words, bits_b.data() + 2 * words, 1};
    std::fill(field_a.begin(), field_a.end(), -1.0f);  // poisoned: both must write the same
    std::fill(field_b.begin(), field_b.end(), -1.0f);
    detail::PoseSums sa, sb;
    detail::PoseTotals ta, tb;
    detail::pose_weights(v, f, a, true, sa, w.data());
    detail::pose_iterate(v, f, a, sa, w.data(), ta, field_a.data(), delta.data());
    detail::pose_weights(v, f, b, true, sb, nullptr);
    detail::pose_iterate(v, f, b, sb, nullptr, tb, field_b.data(), nullptr, tile_rows);
    ++counts.poses;
    EXPECT_EQ(ta.status, tb.status) << pose.anterior_deg << ", " << pose.lateral_deg;
    EXPECT_EQ(ta.iterations, tb.iterations);
    EXPECT_EQ(ta.ambiguous_springs, tb.ambiguous_springs);
    EXPECT_EQ(ta.rescans, 0);  // the cached path never scans
    if (ta.status != SolveStatus::ok) continue;
    ++counts.ok;
    counts.passes += tb.iterations;
    counts.rescans += tb.rescans;
    counts.reverts += tb.reverts;
    EXPECT_NEAR(tb.peak_pressure_mpa, ta.peak_pressure_mpa, 1e-12 * ta.peak_pressure_mpa);
    EXPECT_NEAR(tb.mean_pressure_mpa, ta.mean_pressure_mpa, 1e-12 * ta.mean_pressure_mpa);
    EXPECT_NEAR(tb.contact_area_mm2, ta.contact_area_mm2, 1e-12 * ta.contact_area_mm2);
    int differing = 0;
    for (int e = 0; e < v.n; ++e)
      differing += std::abs(field_b[e] - field_a[e]) > 1e-6f * static_cast<float>(ta.peak_pressure_mpa);
    EXPECT_EQ(differing, 0) << "pressure map entries that differ";
  }
  return counts;
}

// One pose's frame and two independent copies of its bit sets: a path under test (b) against
// a reference (a).
struct TwinPose {
  detail::PoseFrame f;
  std::vector<std::uint32_t> bits_a, bits_b;
  detail::PoseBits a, b;
  TwinPose(const detail::PoseTablesView& v, const Pose& pose) {
    double r[9], t[3];
    pose_transform(pose, r, t);
    f = detail::make_pose_frame(v, r, t);
    const std::size_t words = static_cast<std::size_t>(detail::bit_words(v.n));
    bits_a.assign(3 * words, 0u);
    bits_b.assign(3 * words, 0u);
    a = detail::PoseBits{bits_a.data(), bits_a.data() + words, bits_a.data() + 2 * words, 1};
    b = detail::PoseBits{bits_b.data(), bits_b.data() + words, bits_b.data() + 2 * words, 1};
  }
  TwinPose(const TwinPose&) = delete;
  TwinPose& operator=(const TwinPose&) = delete;
};

// Decides one pass as pose_iterate does without caches: the scan, the exact pass where needed.
void decide_pass(const detail::PoseTablesView& v, const detail::PoseBits& bits, const detail::PoseSums& s,
                 detail::PoseLoop& L) {
  detail::loop_scan_begin(v, s, L);
  detail::loop_scan(v, bits, L, 0, v.n);
  if (!detail::loop_scan_finish(v, bits, L)) {
    detail::loop_decide_begin(v, s, L);
    detail::loop_decide(v, bits, L, 0, v.n, nullptr, nullptr);
  }
}

struct Socket {
  JointModel model;
  Fragment fragment;
};

Socket socket(int rings) {
  AnalyticHip hip;
  hip.rings = rings;
  Socket s{prepare_from_meshes(analytic_hip_input(hip), JointSurfaceConfig{}), {}};
  Cut cut;
  cut.center_mm = Eigen::Vector3d(0.6, -0.4, 0.3);  // off the head centre: gaps change
  s.fragment = cut_fragment(s.model, nullptr, cut);
  return s;
}

std::vector<Pose> random_poses(std::uint32_t seed, int count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-25.0, 35.0);
  std::vector<Pose> poses;
  for (int i = 0; i < count; ++i) poses.push_back(Pose{angle(rng), angle(rng), 0.2 * angle(rng), {0, 0, 0}});
  return poses;
}

TEST(PoseScan, DecidesEveryPassAsTheTwoPassPathAtTheDefaultTolerance) {
  const Socket s = socket(24);
  for (PelvisDofs dofs : {PelvisDofs::all, PelvisDofs::translation}) {
    Config config;
    config.dofs.pelvis = dofs;
    const MechanicsParams params = mechanics_params(config, s.model);
    const SweepTables tables = build_sweep_tables(s.model, s.fragment, params, JointSurfaceConfig{});
    for (int tile_rows : {0, 32, detail::kStrainTileRows}) {
      SCOPED_TRACE(tile_rows);
      const Counts c = compare_paths(tables, random_poses(7 + tile_rows, 24), tile_rows);
      EXPECT_GT(c.ok, c.poses / 2);
      // At 1e-4 few changed springs lie that close to zero: the scan decides alone.
      EXPECT_LT(c.rescans, c.passes / 4) << c.rescans << " of " << c.passes;
    }
  }
}

TEST(PoseScan, RevertsTheChangesOfSpringsWithinTheTolerance) {
  const Socket s = socket(20);
  MechanicsParams params = mechanics_params(Config{}, s.model);
  params.contact_tolerance = 2e-3;  // a few changed springs per pass lie inside it
  const SweepTables tables = build_sweep_tables(s.model, s.fragment, params, JointSurfaceConfig{});
  const Counts c = compare_paths(tables, random_poses(5, 24), detail::kStrainTileRows);
  EXPECT_GT(c.ok, c.poses / 2);
  EXPECT_GT(c.reverts, 0);  // the revert path ran
  EXPECT_LT(c.rescans, c.passes / 2) << c.rescans << " of " << c.passes;  // and mostly sufficed
}

// The GPU's tiled update skips the tiles that detail::rows_to_move reports as unchanged: the
// sums and active sets must come out as if every tile had been visited.
TEST(PoseScan, SkippingTilesWithoutChangesLeavesTheUpdateAlone) {
  const Socket s = socket(48);
  constexpr int kTileRows = 32;  // the rule per word: whole words leave the set in a pass
  Config config;  // a load that lifts the pelvis off most of the head: the first pass drops most springs
  config.load.preset = LoadPreset::custom;
  config.load.multiple_of_body_weight = 3.0;
  config.load.direction = Eigen::Vector3d(0.0, 0.0, 1.0);
  const MechanicsParams params = mechanics_params(config, s.model);
  const SweepTables tables = build_sweep_tables(s.model, s.fragment, params, JointSurfaceConfig{});
  const detail::PoseTablesView v = tables.view();
  const std::size_t words = static_cast<std::size_t>(detail::bit_words(v.n));
  int skipped = 0, visited = 0, passes = 0, emptied = 0, rebuilds = 0;
  for (const Pose& pose : random_poses(3, 12)) {
    const TwinPose twin(v, pose);
    const detail::PoseFrame& f = twin.f;
    const detail::PoseBits &a = twin.a, &b = twin.b;
    const std::vector<std::uint32_t> &bits_a = twin.bits_a, &bits_b = twin.bits_b;
    detail::PoseSums sa, sb;
    detail::pose_weights(v, f, a, true, sa, nullptr);
    detail::pose_weights(v, f, b, true, sb, nullptr);
    detail::PoseLoop la, lb;
    detail::loop_begin(v, f, sa, true, la);
    detail::loop_begin(v, f, sb, true, lb);
    while (la.running && detail::loop_solve(v, f, sa, la)) {
      ASSERT_TRUE(lb.running && detail::loop_solve(v, f, sb, lb));
      decide_pass(v, a, sa, la);
      decide_pass(v, b, sb, lb);
      const bool go_a = detail::loop_update_begin(v, a, sa, la);
      ASSERT_EQ(go_a, detail::loop_update_begin(v, b, sb, lb));
      if (!go_a) break;
      ++passes;
      for (int e0 = 0; e0 < v.n; e0 += kTileRows) {
        const int e1 = std::min(v.n, e0 + kTileRows);
        // A rebuild adds no row of a tile that the whole next set leaves, yet its active words
        // must still be cleared: the case the skip rule must not miss.
        std::uint32_t act = 0, nx = 0;
        for (int wi = e0 / 32; wi * 32 < e1; ++wi) act |= b.active[wi], nx |= b.next[wi];
        emptied += lb.rebuild && act != 0 && nx == 0;
        rebuilds += lb.rebuild && e0 == 0;
        detail::loop_update_rows(v, f, a, sa, la.rebuild, e0, e1, nullptr);  // every tile
        if (detail::rows_to_move(b, lb.rebuild, e0, e1)) {                   // as the GPU
          detail::loop_update_rows(v, f, b, sb, lb.rebuild, e0, e1, nullptr);
          ++visited;
        } else {
          ++skipped;
        }
      }
      ASSERT_EQ(bits_a, bits_b);
      for (int i = 0; i < 21; ++i) {
        ASSERT_EQ(sa.k_move[i], sb.k_move[i]);
        ASSERT_EQ(sa.k_fix[i], sb.k_fix[i]);
        ASSERT_EQ(sa.c_move[i], sb.c_move[i]);
        ASSERT_EQ(sa.c_fix[i], sb.c_fix[i]);
      }
      ASSERT_EQ(sa.area, sb.area);
      ASSERT_EQ(sa.set_hash, sb.set_hash);
      ASSERT_EQ(sa.active, sb.active);
    }
  }
  EXPECT_GT(passes, 12);
  EXPECT_GT(skipped, 0);  // later passes change few springs: most tiles are skipped
  EXPECT_GT(visited, 0);
  EXPECT_GT(rebuilds, 0);
  EXPECT_GT(emptied, 0);  // the case arose
}

// The same additions in the same order: equal up to the compiler's choice of fused
// multiply-adds per instantiation (a row missed or added twice would move a sum by far more).
void expect_same_sums(const detail::PoseSums& a, const detail::PoseSums& b) {
  const auto near = [](double x, double y) { return std::abs(x - y) <= 1e-12 * (std::abs(x) + std::abs(y)); };
  for (int i = 0; i < 21; ++i) {
    EXPECT_TRUE(near(a.k_move[i], b.k_move[i])) << i << ": " << a.k_move[i] << " vs " << b.k_move[i];
    EXPECT_TRUE(near(a.k_fix[i], b.k_fix[i])) << i << ": " << a.k_fix[i] << " vs " << b.k_fix[i];
    EXPECT_TRUE(near(a.c_move[i], b.c_move[i])) << i << ": " << a.c_move[i] << " vs " << b.c_move[i];
    EXPECT_TRUE(near(a.c_fix[i], b.c_fix[i])) << i << ": " << a.c_fix[i] << " vs " << b.c_fix[i];
  }
  EXPECT_TRUE(near(a.area, b.area));
  EXPECT_TRUE(near(a.second, b.second));
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(near(a.first_move[i], b.first_move[i])) << a.first_move[i] << " vs " << b.first_move[i];
    EXPECT_TRUE(near(a.first_fix[i], b.first_fix[i])) << a.first_fix[i] << " vs " << b.first_fix[i];
  }
  EXPECT_EQ(a.active, b.active);
  EXPECT_EQ(a.set_hash, b.set_hash);
}

// The GPU's lockstep kernels keep a group's sums across the tiles (detail::GroupWalk): that
// must give the sums of one walk over the whole table - pose_weights and loop_update.
TEST(PoseScan, AWalkAcrossTilesGivesTheWholeTableSums) {
  const Socket s = socket(24);
  for (double offset : {0.0, 0.5}) {  // the cut through the table: a tile straddles the groups
    Cut cut;
    cut.shape = offset > 0 ? CutShape::plane : CutShape::sphere;
    cut.center_mm = Eigen::Vector3d(0.6, -0.4, offset);
    const Fragment fragment = cut_fragment(s.model, nullptr, cut);
    const MechanicsParams params = mechanics_params(Config{}, s.model);
    const SweepTables tables = build_sweep_tables(s.model, fragment, params, JointSurfaceConfig{});
    const detail::PoseTablesView v = tables.view();
    SCOPED_TRACE(std::to_string(v.n_moving) + " of " + std::to_string(v.n) + " rows move");
    const int tile = detail::kWeightsTileRows;
    int updates = 0;
    for (const Pose& pose : random_poses(13, 6)) {
      const TwinPose twin(v, pose);
      const detail::PoseFrame& f = twin.f;
      const detail::PoseBits &a = twin.a, &b = twin.b;
      const std::vector<std::uint32_t> &bits_a = twin.bits_a, &bits_b = twin.bits_b;
      detail::PoseSums sa, sb;
      detail::pose_weights(v, f, a, true, sa, nullptr);
      detail::clear_sums(sb);
      detail::GroupWalk walk;
      detail::walk_begin(walk);
      for (int e0 = 0; e0 < v.n; e0 += tile) detail::walk_weights(v, f, b, sb, walk, e0, std::min(v.n, e0 + tile));
      detail::walk_end(walk, sb);
      detail::activate_candidates(v, b);
      ASSERT_EQ(bits_a, bits_b);
      expect_same_sums(sa, sb);
      detail::PoseLoop la, lb;
      detail::loop_begin(v, f, sa, true, la);
      detail::loop_begin(v, f, sb, true, lb);
      for (int pass = 0; pass < 3; ++pass) {
        if (!detail::loop_solve(v, f, sa, la) || !detail::loop_solve(v, f, sb, lb)) break;
        decide_pass(v, a, sa, la);
        decide_pass(v, b, sb, lb);
        const bool go = detail::loop_update_begin(v, a, sa, la);
        ASSERT_EQ(go, detail::loop_update_begin(v, b, sb, lb));
        if (!go) break;
        detail::loop_update_rows(v, f, a, sa, la.rebuild, 0, v.n, nullptr);  // as loop_update
        detail::walk_begin(walk);
        for (int e0 = 0; e0 < v.n; e0 += tile)
          detail::walk_update(v, f, b, sb, lb.rebuild, walk, e0, std::min(v.n, e0 + tile));
        detail::walk_end(walk, sb);
        ASSERT_EQ(bits_a, bits_b);
        expect_same_sums(sa, sb);
        ++updates;
      }
    }
    EXPECT_GT(updates, 4);
  }
}

TEST(PoseScan, FallsBackToTheExactDecisionWhenStrainsLieWithinTheTolerance) {
  const Socket s = socket(20);
  Config config;
  MechanicsParams params = mechanics_params(config, s.model);
  params.contact_tolerance = 0.05;  // wide: many changed springs lie inside it
  const SweepTables tables = build_sweep_tables(s.model, s.fragment, params, JointSurfaceConfig{});
  const Counts c = compare_paths(tables, random_poses(11, 24), detail::kStrainTileRows);
  EXPECT_GT(c.ok, c.poses / 2);
  EXPECT_GT(c.rescans, c.passes / 2) << c.rescans << " of " << c.passes;
}

}  // namespace
}  // namespace coxa

namespace coxa {
namespace {

// The updates and the pressures take a candidate's weight from candidate_weight, without the
// tests of triangle_weight: for every candidate it must be the same number, bit for bit, or the
// sums moved by an update would not cancel those the weights pass added. Both frames (a plane
// cut leaves triangles with the pelvis), gaps from the table and a constant thickness, with the
// gap and facing limits tightened so that the rule rejects rows too.
TEST(PoseWeights, ACandidatesWeightIsTheWeightRulesBitForBit) {
  const Socket sphere_cut = socket(24);
  const Socket plane_cut = [&] {
    Socket s{sphere_cut.model, {}};
    Cut cut;
    cut.shape = CutShape::plane;
    cut.axis = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
    s.fragment = cut_fragment(s.model, nullptr, cut);
    return s;
  }();
  const double kIdentity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, kZero[3] = {0, 0, 0};
  for (const Socket* s : {&sphere_cut, &plane_cut}) {
    double median_gap_mm = 0.0;
    for (bool constant : {false, true}) {
      MechanicsParams params = mechanics_params(Config{}, s->model);
      if (constant) params.constant_thickness_mm = 1.5;
      const SweepTables tables = build_sweep_tables(s->model, s->fragment, params, JointSurfaceConfig{});
      detail::PoseTablesView v = tables.view();
      // Limits tight enough that both tests reject rows at these poses: the gap limit at the
      // median gap of the unmoved joint, and a facing limit of 0 degrees (a row whose normal
      // turns further from the head than it was is dropped).
      if (!constant) {
        std::vector<double> gap;
        const detail::PoseFrame unmoved = detail::make_pose_frame(v, kIdentity, kZero);
        for (int e = 0; e < v.n; ++e) gap.push_back(1.0 / detail::candidate_weight(v, unmoved, e));
        std::nth_element(gap.begin(), gap.begin() + gap.size() / 2, gap.end());
        median_gap_mm = gap[gap.size() / 2];
      }
      v.max_gap_mm = median_gap_mm;
      v.cos_max_normal = 1.0;
      int candidates = 0, rejected = 0, fixed_candidates = 0;
      for (const Pose& pose : random_poses(11, 6)) {
        double r[9], t[3];
        pose_transform(pose, r, t);
        const detail::PoseFrame f = detail::make_pose_frame(v, r, t);
        for (int e = 0; e < v.n; ++e) {
          const double w = detail::triangle_weight(v, f, e);
          if (!(w > 0.0)) {
            ++rejected;
            continue;
          }
          ++candidates;
          fixed_candidates += e >= v.n_moving;
          ASSERT_EQ(detail::candidate_weight(v, f, e), w) << "row " << e;
        }
      }
      EXPECT_GT(candidates, 0);
      EXPECT_GT(rejected, 0);  // the tests did reject rows: the rule was exercised both ways
      if (s == &plane_cut) EXPECT_GT(fixed_candidates, 0);
    }
  }
}

}  // namespace
}  // namespace coxa
