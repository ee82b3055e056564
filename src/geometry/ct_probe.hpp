// Sampling a segmented CT along rays from the femoral head centre: trilinear HU, nearest
// label, and sub-voxel bone edges at half height between the bone's cortex and the joint
// space (unbiased for a blurred step edge, unlike a fixed HU threshold).
#pragma once
#include <Eigen/Core>

#include "coxa/volume.hpp"

namespace coxa::geometry {

// Trilinear HU at an LPS point; -1000 (air) where the interpolation cell leaves the volume.
double trilinear_hu(const HuVolume& ct, const Eigen::Vector3d& lps);

class CtProbe {
 public:
  CtProbe(const HuVolume& ct, const LabelVolume& labels) : ct_(ct), labels_(labels) {}

  double hu(const Eigen::Vector3d& lps) const;          // -1000 outside the volume
  std::uint8_t label(const Eigen::Vector3d& lps) const;  // 0 outside the volume

  struct Edges {
    double femur_mm = -1;   // distance to where the femur ends (femoral head surface)
    double pelvis_mm = -1;  // distance to where the pelvis begins beyond it (acetabulum)
  };
  // Walks center + r * dir for r in [r0, r1].
  Edges edges(const Eigen::Vector3d& center, const Eigen::Vector3d& dir, double r0,
              double r1) const;

 private:
  double refine(const Eigen::Vector3d& c, const Eigen::Vector3d& d, double r, bool rising) const;
  const HuVolume& ct_;
  const LabelVolume& labels_;
};

}  // namespace coxa::geometry
