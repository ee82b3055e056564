// The CT probe's rays from the femoral head's centre (geometry/ct_probe.hpp): a gap in the
// femur label of a label voxel or so (the staircase of labels resampled from an oblique grid)
// is the label's roughness and the ray carries on, while a re-entry farther out (the neck)
// still drops the ray.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry/ct_probe.hpp"

namespace coxa {
namespace {

constexpr double head_r = 20.0, socket_r = 23.0;

struct Scene {
  HuVolume ct;
  LabelVolume labels;
};

// A bone ball (femur) inside a bone shell beyond the joint space (pelvis), 0.5 mm voxels,
// centred at the origin.
Scene ball_in_socket() {
  Scene s;
  VolumeGeometry g;
  g.dims = {110, 110, 110};
  g.spacing_mm = Eigen::Vector3d(0.5, 0.5, 0.5);
  g.origin_mm = Eigen::Vector3d::Constant(-27.25);
  s.ct.geometry = s.labels.geometry = g;
  s.ct.data.assign(static_cast<std::size_t>(g.voxel_count()), 60);
  s.labels.data.assign(static_cast<std::size_t>(g.voxel_count()), label_background);
  for (std::int64_t k = 0; k < 110; ++k)
    for (std::int64_t j = 0; j < 110; ++j)
      for (std::int64_t i = 0; i < 110; ++i) {
        const double r = g.to_lps(Eigen::Vector3d(i, j, k)).norm();
        if (r < head_r) s.ct.at(i, j, k) = 1400, s.labels.at(i, j, k) = label_femur;
        if (r > socket_r) s.ct.at(i, j, k) = 1400, s.labels.at(i, j, k) = label_pelvis;
      }
  return s;
}

std::int64_t voxel_at(const VolumeGeometry& g, const Eigen::Vector3d& p, int axis) {
  return std::lround(g.to_index(p)[axis]);
}

TEST(CtProbe, ShortGapInTheFemurLabelIsRoughnessNotTheNeck) {
  Scene s = ball_in_socket();
  const VolumeGeometry& g = s.labels.geometry;
  // A tooth of femur label 1 mm beyond the head's surface along +z, in the joint space (the CT
  // there is soft tissue: the label is wrong, the CT right).
  const Eigen::Vector3d tooth(0, 0, head_r + 1.0);
  const auto ti = voxel_at(g, tooth, 0), tj = voxel_at(g, tooth, 1), tk = voxel_at(g, tooth, 2);
  s.labels.at(ti, tj, tk) = label_femur;
  const geometry::CtProbe probe(s.ct, s.labels);
  const auto up = probe.edges(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 10.0, 30.0);
  EXPECT_NEAR(up.femur_mm, head_r, 0.3);    // from the CT, not the tooth
  EXPECT_NEAR(up.pelvis_mm, socket_r, 0.3);
  // Elsewhere the rays are as before.
  const auto side = probe.edges(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY(), 10.0, 30.0);
  EXPECT_NEAR(side.femur_mm, head_r, 0.3);
  EXPECT_NEAR(side.pelvis_mm, socket_r, 0.3);
}

TEST(CtProbe, ReenteringTheFemurFartherOutDropsTheRay) {
  Scene s = ball_in_socket();
  const VolumeGeometry& g = s.labels.geometry;
  // Along +x, bone of the femur from 4 mm beyond the head (a neck, as a ray toward it meets
  // it) instead of the socket: a beam 4.5 mm wide about the x axis.
  for (std::int64_t k = 50; k < 60; ++k)
    for (std::int64_t j = 50; j < 60; ++j)
      for (std::int64_t i = 0; i < 110; ++i) {
        const double x = g.to_lps(Eigen::Vector3d(i, j, k)).x();
        if (x <= head_r) continue;
        const bool neck = x > head_r + 4.0;
        s.labels.at(i, j, k) = neck ? label_femur : label_background;
        s.ct.at(i, j, k) = neck ? 1400 : 60;
      }
  const geometry::CtProbe probe(s.ct, s.labels);
  const auto e = probe.edges(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), 10.0, 30.0);
  EXPECT_EQ(e.femur_mm, -1.0);
  EXPECT_EQ(e.pelvis_mm, -1.0);
}

}  // namespace
}  // namespace coxa
