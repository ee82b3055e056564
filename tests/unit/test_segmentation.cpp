// segment_hip on synthetic hips with exact ground truth (a ball head on a neck and a vertical
// shaft, a pelvis block with a spherical socket around it), and on make_phantom.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "coxa/error.hpp"
#include "coxa/phantom.hpp"
#include "coxa/segmentation.hpp"

namespace coxa {
namespace {

// Ground truth per voxel.
enum Truth : std::uint8_t { t_none = 0, t_pelvis = 1, t_femur = 2, t_joined = 3 };

struct HipSpec {
  double gap_mm = 3.0;   // joint space between head and socket
  double gap_hu = 60.0;  // its HU inside the socket (above the bone threshold: fused)
  bool bridges = false;  // bone bridges across the joint space (bone-bright, like the cortex)
  int bridge_width = 1;  // their cross-section, voxels (odd)
  bool marrow = true;    // 30 HU marrow in the shaft, open at the volume's bottom
  bool pore = false;     // a closed 30 HU cavity in the head
  double body_hu = 0.0;  // everything that is not bone or joint space
};

struct Hip {
  HuVolume ct;
  std::vector<std::uint8_t> truth;
  Eigen::Vector3d head_lps{0, 0, 0};
};

constexpr double head_r = 20.0;

// A right hip (lateral = -x) around head centre `c` (LPS, mm; sizes in mm, for 1 mm voxels),
// written into `hip` (whose geometry must be set). Voxels outside the hip keep their value.
void draw_right_hip(Hip& hip, const Eigen::Vector3d& c, const HipSpec& spec) {
  const Eigen::Vector3d n = Eigen::Vector3d(1, 0, 1).normalized();  // medial-superior
  const Eigen::Vector3d shaft_top = c - 40.0 * n;                   // neck at 135 degrees
  const auto& g = hip.ct.geometry;
  const double socket = head_r + spec.gap_mm;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d p = g.to_lps(Eigen::Vector3d(i, j, k));
        const Eigen::Vector3d q = p - c;
        if (std::abs(q.x()) > 48 || std::abs(q.y()) > 36) continue;
        const std::size_t v = static_cast<std::size_t>(g.index(i, j, k));
        // Femur: ball, neck (cylinder of radius 10 from c to the shaft top), shaft.
        const double t = std::clamp(q.dot(-n), 0.0, 40.0);
        const bool neck = (q + t * n).norm() <= 10.0;
        const double shaft_d = std::hypot(p.x() - shaft_top.x(), p.y() - shaft_top.y());
        const bool shaft = shaft_d <= 12.0 && p.z() <= shaft_top.z();
        const bool ball = q.norm() <= head_r;
        if (ball || neck || shaft) {
          hip.truth[v] = t_femur;
          const bool in_marrow = spec.marrow && shaft_d <= 6.0 && p.z() < shaft_top.z() - 8;
          const bool in_pore = spec.pore && q.norm() <= 4.0;
          hip.ct.data[v] = (in_marrow || in_pore) ? 30 : 1200;
          continue;
        }
        // Pelvis: a block on the medial-superior side of the opening plane, minus the socket.
        const bool block =
            q.x() >= -35 && q.x() <= 40 && std::abs(q.y()) <= 30 && q.z() <= 35 && n.dot(q) >= -5.0;
        if (block && q.norm() >= socket) {
          hip.truth[v] = t_pelvis;
          hip.ct.data[v] = 1200;
        } else if (block) {
          hip.truth[v] = t_joined;  // joint space inside the socket
          hip.ct.data[v] = static_cast<std::int16_t>(spec.gap_hu);
        }
      }
  if (!spec.bridges) return;
  // Voxel lines along an axis from the head's surface to the socket's, at a few offsets.
  struct Bridge {
    int axis;
    double a, b, sign;  // offsets along the other two axes (in order), direction
  };
  const Bridge bridges[] = {{2, 0, 0, 1}, {2, 8, 0, 1}, {2, -6, 5, 1}, {2, 0, -9, 1},
                            {0, 0, 0, 1}, {0, 7, 7, 1}, {1, 5, 5, 1},  {1, 5, 5, -1}};
  for (const auto& br : bridges) {
    const double off2 = br.a * br.a + br.b * br.b;
    const double from = std::sqrt(head_r * head_r - off2) - 1,
                 to = std::sqrt(socket * socket - off2) + 1;
    for (double s = from; s <= to; s += 0.5) {
      Eigen::Vector3d q;
      const int u = br.axis == 0 ? 1 : 0, w = br.axis == 2 ? 1 : 2;
      const int half = spec.bridge_width / 2;
      for (int du = -half; du <= half; ++du)
        for (int dw = -half; dw <= half; ++dw) {
          q[br.axis] = br.sign * s;
          q[u] = br.a + du;
          q[w] = br.b + dw;
          const Eigen::Vector3d idx = g.to_index(c + q).array().round();
          const auto v = static_cast<std::size_t>(g.index(static_cast<std::int64_t>(idx.x()),
                                                          static_cast<std::int64_t>(idx.y()),
                                                          static_cast<std::int64_t>(idx.z())));
          if (hip.truth[v] == t_none || hip.truth[v] == t_joined) {
            hip.truth[v] = t_joined;
            hip.ct.data[v] = 1200;
          }
        }
    }
  }
}

// One right hip filling a 96 x 80 x 118 volume, head centre at voxel (48, 40, 76).
Hip make_hip(const HipSpec& spec = {}) {
  Hip hip;
  auto& g = hip.ct.geometry;
  g.dims = {96, 80, 118};
  g.origin_mm = Eigen::Vector3d(-48.0, 10.0, -300.0);  // not zero: code must use it
  hip.ct.data.assign(static_cast<std::size_t>(g.voxel_count()),
                     static_cast<std::int16_t>(spec.body_hu));
  hip.truth.assign(hip.ct.data.size(), t_none);
  hip.head_lps = g.to_lps(Eigen::Vector3d(48, 40, 76));
  draw_right_hip(hip, hip.head_lps, spec);
  return hip;
}

std::int64_t count(const std::vector<std::uint8_t>& v, std::uint8_t value) {
  return std::count(v.begin(), v.end(), value);
}

// "truth t labelled l: count" for every voxel whose label differs from the truth.
std::string mismatches(const std::vector<std::uint8_t>& labels,
                       const std::vector<std::uint8_t>& truth) {
  std::int64_t n[4][4] = {};
  for (std::size_t v = 0; v < truth.size(); ++v) ++n[truth[v] & 3][labels[v] & 3];
  std::string out;
  for (int t = 0; t < 4; ++t)
    for (int l = 0; l < 4; ++l)
      if (t != l && n[t][l] > 0)
        out += "truth " + std::to_string(t) + " labelled " + std::to_string(l) + ": " +
               std::to_string(n[t][l]) + "; ";
  return out;
}

// The labels a perfect segmentation gives where nothing joins the bones.
std::vector<std::uint8_t> bones_of(const std::vector<std::uint8_t>& truth) {
  std::vector<std::uint8_t> out = truth;
  std::replace(out.begin(), out.end(), std::uint8_t{t_joined}, std::uint8_t{t_none});
  return out;
}

// Every voxel truly femur or pelvis carries its label; voxels of what joined them (bridges,
// fused joint space) carry either label only within `reach` voxels (Chebyshev) of that side.
void expect_labels_follow_truth(const LabelVolume& labels, const Hip& hip, int reach) {
  const auto& g = hip.ct.geometry;
  ASSERT_EQ(labels.data.size(), hip.truth.size());
  std::int64_t wrong = 0, far = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const auto v = static_cast<std::size_t>(g.index(i, j, k));
        const std::uint8_t t = hip.truth[v], l = labels.data[v];
        if (t == t_femur || t == t_pelvis) {
          wrong += l != t;
          continue;
        }
        if (l == 0) continue;
        if (t == t_none) {
          ++wrong;
          continue;
        }
        bool near = false;
        for (int dk = -reach; dk <= reach && !near; ++dk)
          for (int dj = -reach; dj <= reach && !near; ++dj)
            for (int di = -reach; di <= reach && !near; ++di)
              if (g.inside(i + di, j + dj, k + dk))
                near = hip.truth[static_cast<std::size_t>(g.index(i + di, j + dj, k + dk))] == l;
        far += !near;
      }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(far, 0);
}

SegmentationOptions options(Side side = Side::right, int threads = 0) {
  SegmentationOptions o;
  o.side = side;
  o.threads = threads;
  return o;
}

std::string error_of(const HuVolume& ct, const SegmentationOptions& o) {
  try {
    segment_hip(ct, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(Segmentation, SeparateBonesAreLabelledExactly) {
  const Hip hip = make_hip();
  SegmentationReport report;
  const LabelVolume labels = segment_hip(hip.ct, options(), &report);
  EXPECT_EQ(labels.geometry.dims, hip.ct.geometry.dims);
  EXPECT_EQ(labels.geometry.origin_mm, hip.ct.geometry.origin_mm);
  EXPECT_EQ(mismatches(labels.data, bones_of(hip.truth)), "") << "femur (with marrow), pelvis";
  EXPECT_EQ(report.components, 2);
  EXPECT_EQ(report.split_method, "components");
  EXPECT_EQ(report.femur_voxels, count(hip.truth, t_femur));
  EXPECT_EQ(report.pelvis_voxels, count(hip.truth, t_pelvis));
  EXPECT_EQ(report.bone_voxels, count(hip.truth, t_femur) + count(hip.truth, t_pelvis) -
                                    std::count(hip.ct.data.begin(), hip.ct.data.end(), 30));
}

TEST(Segmentation, MarrowAndClosedPoresAreFilled) {
  HipSpec spec;
  spec.pore = true;
  const Hip hip = make_hip(spec);
  const LabelVolume labels = segment_hip(hip.ct, options());
  std::int64_t low_hu_femur = 0;
  for (std::size_t v = 0; v < hip.truth.size(); ++v)
    if (hip.truth[v] == t_femur && hip.ct.data[v] < 200) {
      ++low_hu_femur;
      EXPECT_EQ(labels.data[v], label_femur);
    }
  EXPECT_GT(low_hu_femur, 3000);  // marrow and pore really were below the threshold
  EXPECT_EQ(mismatches(labels.data, bones_of(hip.truth)), "");
}

TEST(Segmentation, ThinBridgesAcrossTheJointSpaceAreCut) {
  HipSpec spec;
  spec.bridges = true;
  const Hip hip = make_hip(spec);
  SegmentationReport report;
  const LabelVolume labels = segment_hip(hip.ct, options(), &report);
  EXPECT_EQ(report.split_method, "graph_cut");
  EXPECT_EQ(report.components, 1);
  expect_labels_follow_truth(labels, hip, 2);
}

TEST(Segmentation, ThickBridgesAreCutToo) {
  HipSpec spec;
  spec.bridges = true;
  spec.bridge_width = 3;
  const Hip hip = make_hip(spec);
  SegmentationReport report;
  const LabelVolume labels = segment_hip(hip.ct, options(), &report);
  EXPECT_EQ(report.split_method, "graph_cut");
  expect_labels_follow_truth(labels, hip, 3);
}

TEST(Segmentation, FusedJointSpaceIsSplitAtItsValley) {
  HipSpec spec;
  spec.gap_mm = 3.0;
  spec.gap_hu = 450;  // above the threshold all over the socket, below the cortex
  const Hip hip = make_hip(spec);
  SegmentationReport report;
  const LabelVolume labels = segment_hip(hip.ct, options(), &report);
  EXPECT_EQ(report.split_method, "graph_cut");
  expect_labels_follow_truth(labels, hip, 2);
}

TEST(Segmentation, ResultDoesNotDependOnTheThreadCount) {
  HipSpec spec;
  spec.bridges = true;
  const Hip hip = make_hip(spec);
  const LabelVolume one = segment_hip(hip.ct, options(Side::right, 1));
  const LabelVolume three = segment_hip(hip.ct, options(Side::right, 3));
  EXPECT_EQ(mismatches(one.data, three.data), "");
}

TEST(Segmentation, WrongSideIsRefused) {
  const Hip hip = make_hip();
  const std::string what = error_of(hip.ct, options(Side::left));
  EXPECT_NE(what.find("right hip"), std::string::npos) << what;
  EXPECT_NE(what.find("left"), std::string::npos) << what;
}

TEST(Segmentation, MirroredByTheDirectionMatrixIsALeftHip) {
  // The same voxels with the i axis pointing to the patient's right: a left hip.
  Hip hip = make_hip();
  const LabelVolume right = segment_hip(hip.ct, options(Side::right));
  hip.ct.geometry.direction(0, 0) = -1.0;
  hip.ct.geometry.origin_mm.x() = -hip.ct.geometry.origin_mm.x();
  const LabelVolume left = segment_hip(hip.ct, options(Side::left));
  EXPECT_EQ(mismatches(left.data, right.data), "");
  EXPECT_NE(error_of(hip.ct, options(Side::right)).find("left hip"), std::string::npos);
}

TEST(Segmentation, PermutedIndexAxesGiveTheSameLabels) {
  // Rows along LPS y, columns along LPS x: the anatomy must come from to_lps, not from i, j.
  const Hip hip = make_hip();
  const LabelVolume ref = segment_hip(hip.ct, options());
  const auto& g = hip.ct.geometry;
  HuVolume t;
  t.geometry = g;
  t.geometry.dims = {g.dims[1], g.dims[0], g.dims[2]};
  t.geometry.direction << 0, 1, 0, 1, 0, 0, 0, 0, 1;
  t.data.resize(hip.ct.data.size());
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) t.at(j, i, k) = hip.ct.at(i, j, k);
  const LabelVolume labels = segment_hip(t, options());
  std::int64_t differ = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) differ += labels.at(j, i, k) != ref.at(i, j, k);
  EXPECT_EQ(differ, 0);
}

TEST(Segmentation, BothHipsInAFullBodyPickTheRequestedSide) {
  Hip hip;
  auto& g = hip.ct.geometry;
  g.dims = {250, 80, 118};
  g.origin_mm = Eigen::Vector3d(-125.0, -40.0, 0.0);
  hip.ct.data.assign(static_cast<std::size_t>(g.voxel_count()), 0);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d p = g.to_lps(Eigen::Vector3d(i, j, k));
        if (std::pow(p.x() / 118.0, 2) + std::pow(p.y() / 38.0, 2) > 1.0)
          hip.ct.at(i, j, k) = -1000;  // air around the body
      }
  hip.truth.assign(hip.ct.data.size(), t_none);
  draw_right_hip(hip, Eigen::Vector3d(-70, 0, 76), {});
  std::vector<std::uint8_t> right_truth = hip.truth;
  // The left hip: the right one mirrored through x = 0 (voxel i <-> 249 - i).
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0] / 2; ++i) {
        const std::int64_t m = g.dims[0] - 1 - i;
        if (right_truth[static_cast<std::size_t>(g.index(i, j, k))] == t_none) continue;
        hip.ct.at(m, j, k) = hip.ct.at(i, j, k);
        hip.truth[static_cast<std::size_t>(g.index(m, j, k))] =
            right_truth[static_cast<std::size_t>(g.index(i, j, k))];
      }
  for (Side side : {Side::right, Side::left}) {
    const LabelVolume labels = segment_hip(hip.ct, options(side));
    std::int64_t wrong = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const bool on_side = side == Side::right ? i < g.dims[0] / 2 : i >= g.dims[0] / 2;
          const auto v = static_cast<std::size_t>(g.index(i, j, k));
          const std::uint8_t t =
              on_side && hip.truth[v] != t_joined ? hip.truth[v] : std::uint8_t{t_none};
          wrong += labels.data[v] != t;
        }
    EXPECT_EQ(wrong, 0) << to_string(side);
  }
}

TEST(Segmentation, SoftTissueOnlyHasNoBone) {
  HuVolume ct;
  ct.geometry.dims = {40, 40, 40};
  ct.data.assign(40 * 40 * 40, 40);
  const std::string what = error_of(ct, options());
  EXPECT_NE(what.find("no bone above 200 HU"), std::string::npos) << what;
  EXPECT_NE(what.find("bone_threshold_hu"), std::string::npos) << what;
  for (int k = 10; k < 15; ++k)
    for (int j = 10; j < 15; ++j)
      for (int i = 10; i < 15; ++i) ct.at(i, j, k) = 1000;
  EXPECT_NE(error_of(ct, options()).find("only 125 voxels of bone"), std::string::npos);
}

TEST(Segmentation, FieldOfViewAboveTheFemoralHeadIsRefused) {
  const Hip hip = make_hip();
  // Keep the slices from 22 mm above the head centre up: pelvis only.
  const auto& g = hip.ct.geometry;
  const std::int64_t k0 = 76 + 22;
  HuVolume top;
  top.geometry = g;
  top.geometry.dims[2] = g.dims[2] - k0;
  top.geometry.origin_mm = g.to_lps(Eigen::Vector3d(0, 0, static_cast<double>(k0)));
  top.data.assign(hip.ct.data.begin() + g.index(0, 0, k0), hip.ct.data.end());
  const std::string what = error_of(top, options());
  EXPECT_NE(what.find("found 1 bone component on the right side"), std::string::npos) << what;
  EXPECT_NE(what.find("expected a pelvis and a femur"), std::string::npos) << what;
}

TEST(Segmentation, FemurAloneIsRefused) {
  Hip hip = make_hip();
  for (std::size_t v = 0; v < hip.truth.size(); ++v)
    if (hip.truth[v] != t_femur) hip.ct.data[v] = 0;
  const std::string what = error_of(hip.ct, options());
  EXPECT_NE(what.find("expected a pelvis and a femur"), std::string::npos) << what;
}

TEST(Segmentation, MalformedVolumesAreRefused) {
  HuVolume ct;
  ct.geometry.dims = {10, 10, 10};
  ct.data.assign(999, 0);
  EXPECT_THROW(segment_hip(ct, options()), InputError);
  ct.data.assign(1000, 0);
  ct.geometry.spacing_mm.y() = 0;
  EXPECT_THROW(segment_hip(ct, options()), InputError);
}

// ---- make_phantom ----

void expect_head_is_femur(const PhantomSpec& spec, bool expect_erosion) {
  PhantomTruth truth;
  const HuVolume ct = make_phantom(spec, &truth);
  SegmentationOptions o;
  o.side = spec.side;
  SegmentationReport report;
  const LabelVolume labels = segment_hip(ct, o, &report);
  const auto& g = labels.geometry;
  const Eigen::Vector3d c = g.to_index(truth.head_center_lps).array().round();
  EXPECT_EQ(labels.at(static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()),
                      static_cast<std::int64_t>(c.z())),
            label_femur);
  std::int64_t pelvis_in_head = 0, femur_in_socket_wall = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const double d = (g.to_lps(Eigen::Vector3d(i, j, k)) - truth.head_center_lps).norm();
        const std::uint8_t l = labels.at(i, j, k);
        pelvis_in_head += l == label_pelvis && d < truth.head_radius_mm;
        femur_in_socket_wall += l == label_femur && d > truth.socket_radius_mm + 0.5 &&
                                d < truth.socket_radius_mm + 6.0 &&
                                (g.to_lps(Eigen::Vector3d(i, j, k)) - truth.head_center_lps).z() >
                                    0.5 * truth.socket_radius_mm;
      }
  EXPECT_EQ(pelvis_in_head, 0);
  EXPECT_EQ(femur_in_socket_wall, 0);  // the acetabular roof is pelvis
  EXPECT_GT(report.pelvis_voxels, 0);
  EXPECT_GT(report.femur_voxels, 0);
  if (expect_erosion) {
    EXPECT_EQ(report.split_method, "graph_cut");
  }
}

TEST(Segmentation, DefaultPhantomHeadIsFemur) { expect_head_is_femur(PhantomSpec{}, false); }

TEST(Segmentation, LeftPhantomHeadIsFemur) {
  PhantomSpec spec;
  spec.side = Side::left;
  expect_head_is_femur(spec, false);
}

TEST(Segmentation, NarrowJointSpacePhantomIsSplit) {
  PhantomSpec spec;
  spec.joint_space_mm = 1.5;
  expect_head_is_femur(spec, true);
}

TEST(Segmentation, PhantomOfTheOtherSideIsRefused) {
  PhantomSpec spec;
  spec.side = Side::left;
  const HuVolume ct = make_phantom(spec);
  EXPECT_NE(error_of(ct, options(Side::right)).find("left hip"), std::string::npos);
}

}  // namespace
}  // namespace coxa
