// Bone segmentation of a hip CT into pelvis and femur of one side (physics.md section 6 and
// the CT-to-model issue): threshold, connected components, hole filling, and separation of
// pelvis and femur where the threshold joins them across the joint space.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "coxa/joint_model.hpp"
#include "coxa/volume.hpp"

namespace coxa {

struct SegmentationOptions {
  double bone_threshold_hu = 200.0;
  Side side = Side::right;   // which hip to label (patient right = -x in LPS)
  int threads = 0;
};

struct SegmentationReport {
  std::int64_t bone_voxels = 0;
  int components = 0;            // connected bone components above the size floor
  bool separated_by_erosion = false;  // pelvis and femur were joined and had to be split
  int erosion_steps = 0;
  std::int64_t pelvis_voxels = 0, femur_voxels = 0;
};

// Labels pelvis (1) and femur (2) of the chosen side. Throws InputError (exit 3) naming what
// is wrong when: no voxel reaches the bone threshold ("the volume holds no bone above 200 HU"),
// or no pelvis and femur can be told apart on that side.
LabelVolume segment_hip(const HuVolume& ct, const SegmentationOptions& options,
                        SegmentationReport* report = nullptr);

}  // namespace coxa
