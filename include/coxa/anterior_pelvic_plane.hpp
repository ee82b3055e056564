// The anterior pelvic plane (APP, Lewinnek's plane: both anterior superior iliac spines and the
// pubic tubercles) from its landmarks, its orientation in the scanner, the plausibility checks
// the landmark search must pass, and the hip frame built on it (docs/physics.md "Frames").
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>

#include "coxa/model_types.hpp"
#include "coxa/pelvic_landmarks.hpp"

namespace coxa {

// The midpoint of the two pubic points: the plane passes through it and both ASIS.
Eigen::Vector3d pubic_midpoint_mm(const PelvicLandmarks& landmarks);

// Unit normal of the plane through both ASIS and the pubic midpoint, pointing anterior (LPS).
Eigen::Vector3d app_anterior_normal(const PelvicLandmarks& landmarks);

double inter_asis_distance_mm(const PelvicLandmarks& landmarks);

// Distance of the pubic midpoint from the line through both ASIS (the plane's height).
double app_height_mm(const PelvicLandmarks& landmarks);

// The plane relative to the scanner's coronal plane, from its anterior normal n (LPS):
// - tilt_deg: about the left-right axis, atan2(-n_z, -n_y); positive when the ASIS lie anterior
//   of the pubic tubercles (anterior pelvic tilt, the normal tipped inferiorly).
// - rotation_deg: about the superior axis, atan2(n_x, -n_y); positive when the normal turns to
//   the patient's left (the right ASIS stands further forward than the left).
// - angle_deg: the whole angle between the normal and the scanner's anterior axis.
struct AppOrientation {
  double tilt_deg = 0, rotation_deg = 0, angle_deg = 0;
};
AppOrientation app_orientation(const PelvicLandmarks& landmarks);

// Plausibility limits for an adult pelvis scanned supine (wide: they reject a wrong point, not
// an unusual patient).
struct AppPlausibility {
  double inter_asis_min_mm = 170, inter_asis_max_mm = 330;  // adult mean about 230-250 mm
  double height_min_mm = 50, height_max_mm = 150;           // adult mean about 80-100 mm
  double max_angle_to_coronal_deg = 35;  // supine tilt is mostly within -15..+20 deg
  // The pubic midpoint's position along the inter-ASIS segment (0 right ASIS, 1 left): the
  // symphysis lies near the middle.
  double pubic_between_min = 0.25, pubic_between_max = 0.75;
};

// Why the landmarks cannot be an adult's APP (a sentence naming the failed check and its
// numbers), or nothing when they pass.
std::optional<std::string> implausible_pelvic_landmarks(const PelvicLandmarks& landmarks,
                                                        const AppPlausibility& limits = {});

// The hip-frame -> patient (LPS) map of the APP frame: origin at the femoral head centre; y
// anterior = the APP's anterior normal; x lateral = the inter-ASIS direction toward the analysed
// side, made orthogonal to y; z superior completes the frame, right-handed for a right hip and
// mirrored (det -1) for a left hip as hip_frame_from_patient_axes is. With a pelvis square to
// the scanner it equals hip_frame_from_patient_axes.
Eigen::Matrix4d hip_frame_from_anterior_pelvic_plane(const Eigen::Vector3d& head_center_lps,
                                                     Side side, const PelvicLandmarks& landmarks);

}  // namespace coxa
