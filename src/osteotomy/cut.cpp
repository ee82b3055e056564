// Cuts, poses and the moved joint surface (include/coxa/osteotomy.hpp).
#include <fmt/format.h>

#include <cmath>

#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/osteotomy.hpp"
#include "coxa/units.hpp"

namespace coxa {

bool Cut::inside(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - center_mm;
  switch (shape) {
    case CutShape::sphere:
      return d.squaredNorm() < radius_mm * radius_mm;
    case CutShape::plane:
      return d.dot(axis) < 0.0;
    case CutShape::cylinder: {
      const Eigen::Vector3d radial = d - d.dot(axis) * axis;
      return radial.squaredNorm() < radius_mm * radius_mm;
    }
  }
  return false;
}

Cut cut_from_config(const OsteotomyConfig& config, const JointModel& model) {
  Cut cut;
  if (config.cut == "sphere") cut.shape = CutShape::sphere;
  else if (config.cut == "plane") cut.shape = CutShape::plane;
  else if (config.cut == "cylinder") cut.shape = CutShape::cylinder;
  else
    throw ConfigError(fmt::format("osteotomy.cut = \"{}\"; expected sphere, plane or cylinder",
                                  config.cut));
  cut.radius_mm = config.radius_mm;
  cut.center_mm = config.center_mm ? *config.center_mm
                                   : model.acetabulum_center_mm.value_or(model.head_center_mm);
  // Plane: the fragment is lateral of a sagittal plane through the centre. Cylinder: an
  // anterior-posterior axis through the centre (the fragment is the disc around it).
  cut.axis = cut.shape == CutShape::cylinder ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(-1, 0, 0);
  return cut;
}

double moved_thickness(const JointModel& model, std::size_t e, const Eigen::Vector3d& moved_centroid,
                       const JointSurfaceConfig&) {
  const JointSurface& s = model.surface;
  const double r_moved = (moved_centroid - model.head_center_mm).norm();
  if (s.thickness_mm.empty()) return r_moved - model.head_radius_mm;
  const double r0 = (s.centroid(e) - model.head_center_mm).norm();
  return s.thickness_mm[e] + (r_moved - r0);
}

double spring_length_limit_mm(const JointModel& model, std::size_t e, const JointSurfaceConfig& config) {
  const JointSurface& s = model.surface;
  return s.initial_gap_mm.empty() ? config.max_gap_mm
                                  : config.max_gap_mm + (s.thickness_mm[e] - s.initial_gap_mm[e]);
}

bool still_faces_head(const JointModel& model, std::size_t e, const Eigen::Vector3d& c,
                      const Eigen::Vector3d& n, const JointSurfaceConfig& config) {
  const JointSurface& s = model.surface;
  const double facing = n.dot((model.head_center_mm - c).normalized());
  const double facing0 = s.normal[e].dot((model.head_center_mm - s.centroid(e)).normalized());
  // A triangle the model already holds at a steeper angle (a rim sliver) is not dropped for
  // that angle; only turning further away than both limits takes it out.
  return facing >= std::min(std::cos(deg_to_rad(config.max_normal_angle_deg)), facing0 - 1e-12);
}

Eigen::Matrix3d pose_rotation(const Pose& pose) {
  const Eigen::Matrix3d ant =
      Eigen::AngleAxisd(-deg_to_rad(pose.anterior_deg), Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d lat =
      Eigen::AngleAxisd(deg_to_rad(pose.lateral_deg), Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d ax =
      Eigen::AngleAxisd(deg_to_rad(pose.axial_deg), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return ax * lat * ant;
}

JointModel posed_model(const JointModel& model, const Fragment& fragment, const Pose& pose,
                       const JointSurfaceConfig& config, std::vector<std::uint8_t>* kept) {
  const JointSurface& s = model.surface;
  const Eigen::Matrix3d r = pose_rotation(pose);
  const Eigen::Vector3d o = fragment.cut.center_mm;
  JointModel out = model;
  JointSurface& t = out.surface;
  t.vertices_mm.clear();
  t.triangles.clear();
  t.normal.clear();
  t.area_mm2.clear();
  t.thickness_mm.clear();
  t.initial_gap_mm.clear();
  if (kept) kept->assign(s.size(), 0);
  std::vector<std::int32_t> map_fixed(s.vertices_mm.size(), -1), map_moved(s.vertices_mm.size(), -1);
  auto vertex = [&](std::int32_t v, bool moves) {
    auto& slot = (moves ? map_moved : map_fixed)[static_cast<std::size_t>(v)];
    if (slot < 0) {
      const Eigen::Vector3d p = s.vertices_mm[static_cast<std::size_t>(v)];
      slot = static_cast<std::int32_t>(t.vertices_mm.size());
      t.vertices_mm.push_back(moves ? Eigen::Vector3d(o + r * (p - o) + pose.translation_mm) : p);
    }
    return slot;
  };
  for (std::size_t e = 0; e < s.size(); ++e) {
    const bool moves = fragment.triangle_moves.empty() || fragment.triangle_moves[e];
    const Eigen::Vector3d n = moves ? Eigen::Vector3d(r * s.normal[e]) : s.normal[e];
    Eigen::Vector3d c = s.centroid(e);
    if (moves) c = o + r * (c - o) + pose.translation_mm;
    // Thickness: the measured one plus the change of the triangle's radial distance from the
    // fixed femoral head centre, so the unmoved pose keeps exactly the model's thickness (a CT
    // model measures it bone to bone, which a sphere only approximates). Without a measured
    // thickness, the gap to the head sphere. A triangle has left the femoral articular
    // surface when that thickness leaves (0, max_gap_mm] or it no longer faces the head.
    const double h = moved_thickness(model, e, c, config);
    if (!(h > 0.0) || h > spring_length_limit_mm(model, e, config)) continue;
    if (!still_faces_head(model, e, c, n, config)) continue;
    std::array<std::int32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) tri[k] = vertex(s.triangles[e][k], moves);
    t.triangles.push_back(tri);
    t.normal.push_back(n);
    t.area_mm2.push_back(s.area_mm2[e]);  // rigid motion keeps the area
    t.thickness_mm.push_back(h);
    // The articular gap moves with the spring length; the cartilage h - g does not (the sweep's
    // rule, detail::row_gap_at).
    if (!s.initial_gap_mm.empty()) t.initial_gap_mm.push_back(h - (s.thickness_mm[e] - s.initial_gap_mm[e]));
    if (kept) (*kept)[e] = 1;
  }
  // Recompute areas from the moved vertices so validate() holds to rounding.
  for (std::size_t e = 0; e < t.size(); ++e)
    t.area_mm2[e] = 0.5 * (t.vertex(e, 1) - t.vertex(e, 0)).cross(t.vertex(e, 2) - t.vertex(e, 0)).norm();
  return out;
}

}  // namespace coxa
