// The landmarks of the anterior pelvic plane (APP) as found on a CT, or why they were not: what
// the landmark search (find_pelvic_landmarks, coxa_segmentation) hands to the hip frame
// (prepare_from_ct, coxa_core) and what the model file records. Data only.
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>

namespace coxa {

// All in patient (LPS) mm. The pubic points are the anterior-most points of the right and left
// pubic bodies as seen along the plane's normal: the pubic tubercles, or the symphysis's front
// where it stands further forward.
struct PelvicLandmarks {
  Eigen::Vector3d asis_right_mm{0, 0, 0};   // anterior superior iliac spine, patient right
  Eigen::Vector3d asis_left_mm{0, 0, 0};
  Eigen::Vector3d pubic_right_mm{0, 0, 0};
  Eigen::Vector3d pubic_left_mm{0, 0, 0};
};

// The outcome of one search: the landmarks when they were found and passed the plausibility
// checks, else `reason` says what was missing or implausible. The rest is for the log and the
// tests.
struct PelvicLandmarkSearch {
  std::optional<PelvicLandmarks> landmarks;
  std::string reason;  // empty when landmarks were found
  // The femoral head centres the search anchored its regions on (LPS mm), when both were found.
  std::optional<Eigen::Vector3d> head_right_mm, head_left_mm;
  int iterations = 0;  // of the tangent-plane iteration
};

}  // namespace coxa
