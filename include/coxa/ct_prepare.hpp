// From a segmented hip CT to the joint model: the femoral head sphere, the acetabular joint
// surface with its joint-space thickness, the sphere inscribed in the acetabulum, coverage.
#pragma once
#include <string>

#include "coxa/config.hpp"
#include "coxa/coverage.hpp"
#include "coxa/model_types.hpp"
#include "coxa/pelvic_landmarks.hpp"
#include "coxa/volume.hpp"

namespace coxa {

struct CtPrepareReport {
  double head_fit_rms_mm = 0;
  std::size_t head_surface_points = 0;
  std::size_t directions_sampled = 0, directions_covered = 0;
  std::size_t springs = 0;
  double thickness_min_mm = 0, thickness_median_mm = 0, thickness_max_mm = 0;
  double seconds_head = 0, seconds_surface = 0, seconds_coverage = 0;
};

// Builds the model of the hip labelled in `labels` (pelvis 1, femur 2). Throws InputError
// (exit 3) when no spherical femoral head is found, when the field of view does not hold the
// whole head ("the field of view does not hold the whole femoral head: ..."), or when no
// acetabular surface faces the head within joint_surface.max_gap_mm.
//
// The hip frame, and so the coverage angles, are built on the anterior pelvic plane when
// `pelvis` (find_pelvic_landmarks' outcome) holds landmarks and its femoral head on `side` lies
// within 15 mm of the head fitted here; otherwise on the patient axes, with the reason in
// model.frame_fallback_reason (without `pelvis`: "no pelvic landmark search was run").
JointModel prepare_from_ct(const HuVolume& ct, const LabelVolume& labels, Side side,
                           const JointSurfaceConfig& config, CtPrepareReport* report = nullptr,
                           const PelvicLandmarkSearch* pelvis = nullptr);

}  // namespace coxa
