// The hip frame of physics.md section 6 built from the patient (LPS) axes: origin at the
// femoral head centre, x lateral, y anterior, z superior. For a right hip lateral is patient
// right (-x in LPS); for a left hip it is +x, which makes the frame left-handed: that is the
// mirror that lets left and right hips be compared in one (right-hip) convention.
#include "coxa/error.hpp"
#include "coxa/prepare.hpp"

namespace coxa {

MeshFrame mesh_frame_from_string(const std::string& text) {
  if (text == "lps" || text == "LPS") return MeshFrame::lps;
  if (text == "ras" || text == "RAS") return MeshFrame::ras;
  throw ConfigError("mesh frame '" + text + "' is not known; expected 'lps' or 'ras'");
}

Eigen::Matrix4d hip_frame_from_patient_axes(const Eigen::Vector3d& head_center_lps, Side side) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const Eigen::Vector3d lateral(side == Side::right ? -1.0 : 1.0, 0.0, 0.0);
  const Eigen::Vector3d anterior(0.0, -1.0, 0.0);
  const Eigen::Vector3d superior(0.0, 0.0, 1.0);
  m.block<3, 1>(0, 0) = lateral;
  m.block<3, 1>(0, 1) = anterior;
  m.block<3, 1>(0, 2) = superior;
  m.block<3, 1>(0, 3) = head_center_lps;
  return m;
}

}  // namespace coxa
