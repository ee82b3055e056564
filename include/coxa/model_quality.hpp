// What `coxa prepare CT` found, for the user to judge the model by: the bones' voxel counts,
// the femoral head fit, the joint-space thickness over the joint surface, how the bones were
// told apart and in which frame the coverage was measured, with a warning for each value that
// lies outside the adult range (docs/segmentation.md, "Quality report").
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "coxa/ct_prepare.hpp"
#include "coxa/model_types.hpp"
#include "coxa/volume.hpp"

namespace coxa {

// Adult ranges the warnings use (docs/segmentation.md cites them).
inline constexpr double adult_head_radius_min_mm = 19.0, adult_head_radius_max_mm = 30.0;
inline constexpr double adult_joint_space_min_mm = 1.0, adult_joint_space_max_mm = 6.0;
// Coarser than this along any axis, the rim and the joint space are not resolved.
inline constexpr double thick_slice_mm = 3.0;

struct ModelQuality {
  std::int64_t pelvis_voxels = 0, femur_voxels = 0;
  double head_radius_mm = 0, head_fit_rms_mm = 0;
  // Joint-space (spring) thickness percentiles over the joint surface's triangles, by area,
  // at spring_length_percentiles (spring_lengths.hpp).
  std::array<double, 5> joint_space_mm{};
  std::string segmentation_method;  // "coxa" | "external_labels"
  std::string split_method;         // coxa: "components" | "graph_cut"; else empty
  std::string frame_source;         // the model's hip frame
  std::vector<std::string> warnings;
};

ModelQuality assess_model(const JointModel& model, const LabelVolume& labels,
                          const CtPrepareReport& report, const std::string& segmentation_method,
                          const std::string& split_method);

}  // namespace coxa
