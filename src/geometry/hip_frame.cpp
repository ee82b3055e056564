// The hip frame of physics.md section 6: origin at the femoral head centre, x lateral, y
// anterior, z superior, built from the patient (LPS) axes or from the anterior pelvic plane.
// For a right hip lateral is patient right (-x in LPS); for a left hip it is +x, which makes the
// frame left-handed: that is the mirror that lets left and right hips be compared in one
// (right-hip) convention.
#include <Eigen/Geometry>

#include "coxa/anterior_pelvic_plane.hpp"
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

Eigen::Matrix4d hip_frame_from_anterior_pelvic_plane(const Eigen::Vector3d& head_center_lps,
                                                     Side side, const PelvicLandmarks& landmarks) {
  const Eigen::Vector3d anterior = app_anterior_normal(landmarks);
  const Eigen::Vector3d toward_side = side == Side::right
                                          ? Eigen::Vector3d(landmarks.asis_right_mm - landmarks.asis_left_mm)
                                          : Eigen::Vector3d(landmarks.asis_left_mm - landmarks.asis_right_mm);
  // The inter-ASIS line lies in the plane by construction; projecting out the normal only
  // guards against rounding.
  Eigen::Vector3d lateral = toward_side - toward_side.dot(anterior) * anterior;
  if (!(lateral.norm() > 0))
    throw InputError("the anterior pelvic plane's landmarks are degenerate: both ASIS coincide");
  lateral.normalize();
  // Right hip: x cross y (right-handed); left hip: y cross x, the mirror. Both point superior
  // for a pelvis with its pubis below the ASIS.
  const Eigen::Vector3d superior =
      side == Side::right ? lateral.cross(anterior) : anterior.cross(lateral);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1>(0, 0) = lateral;
  m.block<3, 1>(0, 1) = anterior;
  m.block<3, 1>(0, 2) = superior;
  m.block<3, 1>(0, 3) = head_center_lps;
  return m;
}

}  // namespace coxa
