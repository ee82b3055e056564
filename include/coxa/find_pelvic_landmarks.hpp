// The anterior pelvic plane's landmarks (both anterior superior iliac spines, both pubic
// tubercles) found on a CT's bone, for the hip frame (docs/physics.md "Frames"). Part of
// coxa_segmentation; independent of segment_hip: it needs the CT and the bone threshold only.
#pragma once
#include "coxa/anterior_pelvic_plane.hpp"
#include "coxa/pelvic_landmarks.hpp"
#include "coxa/volume.hpp"

namespace coxa {

struct PelvicLandmarkOptions {
  double bone_threshold_hu = 200.0;
  int threads = 0;
  AppPlausibility limits;
};

// Finds the landmarks as the plane tangent to the pelvis's anterior side:
// 1. the bone (HU >= threshold) in 6-connected components;
// 2. both femoral heads, by sphere votes (a head and its socket are concentric spheres);
// 3. the pelvis: the components that hold an acetabular roof over either head (not the ribs,
//    hands, couch, contrast-filled bowel or vessels, which do not reach it);
// 4. four regions of that bone placed on the two heads: above each hip and lateral (an ASIS),
//    and either side of the midline at the level of the hips (a pubic body);
// 5. from the scanner's anterior axis, the bone point farthest along the normal in each region,
//    the plane through both ASIS points and the pubic points' midpoint, repeated until the
//    normal settles.
// Returns the landmarks, or no landmarks and the reason: a field of view too narrow for both
// ASIS (a hip CT, the one-hip phantom), no pair of femoral heads, a region without pelvic
// bone, or a plane that fails implausible_pelvic_landmarks. Never throws on a valid volume.
PelvicLandmarkSearch find_pelvic_landmarks(const HuVolume& ct,
                                           const PelvicLandmarkOptions& options = {});

}  // namespace coxa
