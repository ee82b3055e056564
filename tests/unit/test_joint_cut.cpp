// The cut across the joint against the phantom's ground truth (make_phantom_labels) where the
// scan is too coarse to resolve the joint space: 3 mm slices, as on the real planning CT, so
// the threshold joins the femoral head to the acetabular roof and the graph cut must split
// them. The labels must agree with the truth (Dice), and the model built on them must measure
// the head and the coverage the phantom was built with.
#include <gtest/gtest.h>

#include "coxa/ct_prepare.hpp"
#include "coxa/phantom.hpp"
#include "coxa/segmentation.hpp"

namespace coxa {
namespace {

double dice(const LabelVolume& a, const LabelVolume& b, std::uint8_t label) {
  std::int64_t both = 0, na = 0, nb = 0;
  for (std::size_t v = 0; v < a.data.size(); ++v) {
    const bool in_a = a.data[v] == label, in_b = b.data[v] == label;
    both += in_a && in_b;
    na += in_a;
    nb += in_b;
  }
  return na + nb > 0 ? 2.0 * static_cast<double>(both) / static_cast<double>(na + nb) : 0.0;
}

struct Case {
  double slice_mm, joint_space_mm, lce_deg, head_radius_mm;
};

class ThickSlices : public ::testing::TestWithParam<Case> {};

TEST_P(ThickSlices, TheCutFollowsTheTruthAndTheModelMeasuresThePhantom) {
  const Case c = GetParam();
  PhantomSpec spec;
  spec.spacing_xy_mm = 0.8;
  spec.spacing_z_mm = c.slice_mm;
  spec.nx = spec.ny = 150;
  spec.nz = static_cast<std::int64_t>(std::ceil(110.0 / c.slice_mm));
  spec.joint_space_mm = c.joint_space_mm;
  spec.lce_deg = c.lce_deg;
  spec.head_radius_mm = c.head_radius_mm;
  PhantomTruth truth;
  const HuVolume ct = make_phantom(spec, &truth);
  const LabelVolume expected = make_phantom_labels(spec);
  SegmentationOptions options;
  SegmentationReport report;
  const LabelVolume labels = segment_hip(ct, options, &report);
  EXPECT_EQ(report.split_method, "graph_cut") << "the slices fuse the joint at the threshold";
  // The truth has no partial volume; a voxel's worth of boundary either way is within these.
  EXPECT_GT(dice(labels, expected, label_femur), 0.9);
  EXPECT_GT(dice(labels, expected, label_pelvis), 0.9);
  const JointModel model = prepare_from_ct(ct, labels, Side::right, JointSurfaceConfig{});
  EXPECT_NEAR(model.head_radius_mm, truth.head_radius_mm, 1.0);
  EXPECT_NEAR((model.hip_to_patient.block<3, 1>(0, 3) - truth.head_center_lps).norm(), 0.0, 1.5);
  EXPECT_NEAR(model.coverage->lce_deg, truth.lce_deg, 4.0);
  EXPECT_GT(model.coverage->ace_deg, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Phantom, ThickSlices,
                         // Head radii that put the narrow joint at different slice phases.
                         ::testing::Values(Case{3.0, 2.0, 25.0, 24.0}, Case{3.0, 1.5, 10.0, 24.0},
                                           Case{2.0, 1.5, 35.0, 24.0}, Case{3.0, 1.5, 25.0, 21.0},
                                           Case{3.0, 1.5, 25.0, 22.0}, Case{3.0, 2.0, 25.0, 27.5}));

}  // namespace
}  // namespace coxa
