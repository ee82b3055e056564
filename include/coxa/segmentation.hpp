// Bone segmentation of a hip CT into pelvis and femur of one side (docs/segmentation.md):
// threshold, connected components, hole filling, and, where the threshold joins pelvis and femur
// across the joint space, a minimum cut between a femur seed and a pelvis seed placed from the
// femoral head that a Hough transform finds, cheap where the Hessian shows a dark plate.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "coxa/model_types.hpp"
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
  // How pelvis and femur were told apart: "components" (the threshold left them apart) or
  // "graph_cut" (joined across the joint space and cut there).
  std::string split_method;
  double cut_r_out_mm = 0;  // graph_cut: the pelvis seed lay this far from the head centre
  std::int64_t pelvis_voxels = 0, femur_voxels = 0;
};

// Labels pelvis (1) and femur (2) of the chosen side. Throws InputError (exit 3) naming what
// is wrong when: no voxel reaches the bone threshold ("the volume holds no bone above 200 HU"),
// or no pelvis and femur can be told apart on that side.
LabelVolume segment_hip(const HuVolume& ct, const SegmentationOptions& options,
                        SegmentationReport* report = nullptr);

}  // namespace coxa
