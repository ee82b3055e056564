// The anterior pelvic plane's measures and plausibility checks (definitions in
// anterior_pelvic_plane.hpp).
#include "coxa/anterior_pelvic_plane.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "coxa/units.hpp"

namespace coxa {

Eigen::Vector3d pubic_midpoint_mm(const PelvicLandmarks& l) {
  return 0.5 * (l.pubic_right_mm + l.pubic_left_mm);
}

Eigen::Vector3d app_anterior_normal(const PelvicLandmarks& l) {
  const Eigen::Vector3d across = l.asis_left_mm - l.asis_right_mm;
  const Eigen::Vector3d down = pubic_midpoint_mm(l) - l.asis_right_mm;
  Eigen::Vector3d n = down.cross(across);  // anterior when the pubis lies below the ASIS
  if (!(n.norm() > 0)) return Eigen::Vector3d(0, -1, 0);  // degenerate: the checks reject it
  n.normalize();
  // Of the two normals, the one toward the scanner's anterior (LPS -y), whatever the pose.
  return n.y() <= 0 ? n : Eigen::Vector3d(-n);
}

double inter_asis_distance_mm(const PelvicLandmarks& l) {
  return (l.asis_left_mm - l.asis_right_mm).norm();
}

double app_height_mm(const PelvicLandmarks& l) {
  const Eigen::Vector3d across = l.asis_left_mm - l.asis_right_mm;
  const Eigen::Vector3d to_pubis = pubic_midpoint_mm(l) - l.asis_right_mm;
  if (!(across.norm() > 0)) return to_pubis.norm();
  return across.cross(to_pubis).norm() / across.norm();
}

AppOrientation app_orientation(const PelvicLandmarks& l) {
  const Eigen::Vector3d n = app_anterior_normal(l);
  AppOrientation o;
  o.tilt_deg = rad_to_deg(std::atan2(-n.z(), -n.y()));
  o.rotation_deg = rad_to_deg(std::atan2(n.x(), -n.y()));
  o.angle_deg = rad_to_deg(std::acos(std::clamp(-n.y(), -1.0, 1.0)));
  return o;
}

std::optional<std::string> implausible_pelvic_landmarks(const PelvicLandmarks& l,
                                                        const AppPlausibility& lim) {
  const double w = inter_asis_distance_mm(l);
  if (!(w >= lim.inter_asis_min_mm && w <= lim.inter_asis_max_mm))
    return fmt::format("the two ASIS found lie {:.0f} mm apart; an adult's lie {:.0f}-{:.0f} mm apart",
                       w, lim.inter_asis_min_mm, lim.inter_asis_max_mm);
  const Eigen::Vector3d across = (l.asis_left_mm - l.asis_right_mm) / w;
  const double t = across.dot(pubic_midpoint_mm(l) - l.asis_right_mm) / w;
  if (!(t >= lim.pubic_between_min && t <= lim.pubic_between_max))
    return fmt::format("the pubic point found lies at {:.0f} % of the way from the right ASIS to "
                       "the left; expected near the middle ({:.0f}-{:.0f} %)",
                       100 * t, 100 * lim.pubic_between_min, 100 * lim.pubic_between_max);
  const double h = app_height_mm(l);
  if (!(h >= lim.height_min_mm && h <= lim.height_max_mm))
    return fmt::format("the pubic point found lies {:.0f} mm from the line through both ASIS; "
                       "an adult's lies {:.0f}-{:.0f} mm from it",
                       h, lim.height_min_mm, lim.height_max_mm);
  if (!(pubic_midpoint_mm(l).z() < 0.5 * (l.asis_right_mm.z() + l.asis_left_mm.z())))
    return std::string("the pubic point found lies above the ASIS; expected a supine scan, head "
                       "superior");
  const AppOrientation o = app_orientation(l);
  if (!(o.angle_deg <= lim.max_angle_to_coronal_deg))
    return fmt::format("the plane found is turned {:.0f} deg from the scanner's coronal plane "
                       "(tilt {:.0f} deg, rotation {:.0f} deg); expected at most {:.0f} deg for "
                       "a supine scan",
                       o.angle_deg, o.tilt_deg, o.rotation_deg, lim.max_angle_to_coronal_deg);
  return std::nullopt;
}

}  // namespace coxa
