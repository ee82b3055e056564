// JointModel helpers: names of sides, local frames, and the consistency check every model
// passes before it is solved or written.
#include "coxa/model_types.hpp"

#include <fmt/format.h>

#include <cmath>

#include "coxa/error.hpp"

namespace coxa {

std::string to_string(Side side) { return side == Side::left ? "left" : "right"; }

Side side_from_string(const std::string& text) {
  if (text == "left") return Side::left;
  if (text == "right") return Side::right;
  throw ConfigError(fmt::format("side '{}' is not known; expected 'left' or 'right'", text));
}

void JointSurface::local_frame(std::size_t tri, Eigen::Vector3d& t1, Eigen::Vector3d& t2) const {
  const Eigen::Vector3d& n = normal[tri];
  Eigen::Vector3d e = vertex(tri, 1) - vertex(tri, 0);
  e -= e.dot(n) * n;  // the edge lies in the plane already; this removes rounding
  t1 = e.normalized();
  t2 = n.cross(t1);
}

namespace {
bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }
}  // namespace

void JointModel::validate() const {
  const JointSurface& s = surface;
  const std::size_t m = s.triangles.size();
  auto fail = [](const std::string& what) { throw InputError("joint model: " + what); };
  // An empty thickness array means "not measured" (the config's fallback is used).
  const bool thickness_ok = s.thickness_mm.size() == m || s.thickness_mm.empty();
  if (s.normal.size() != m || s.area_mm2.size() != m || !thickness_ok)
    fail(fmt::format("per-triangle arrays differ in length: {} triangles, {} normals, {} areas, "
                     "{} thicknesses; expected all equal",
                     m, s.normal.size(), s.area_mm2.size(), s.thickness_mm.size()));
  if (!s.initial_gap_mm.empty() && (s.initial_gap_mm.size() != m || s.thickness_mm.size() != m))
    fail(fmt::format("{} initial gaps for {} triangles with {} thicknesses; expected one gap per "
                     "triangle, and measured thicknesses",
                     s.initial_gap_mm.size(), m, s.thickness_mm.size()));
  for (std::size_t v = 0; v < s.vertices_mm.size(); ++v)
    if (!finite(s.vertices_mm[v])) fail(fmt::format("vertex {} is not finite", v));
  const auto nv = static_cast<std::int64_t>(s.vertices_mm.size());
  for (std::size_t t = 0; t < m; ++t) {
    for (int c = 0; c < 3; ++c)
      if (s.triangles[t][c] < 0 || s.triangles[t][c] >= nv)
        fail(fmt::format("triangle {} refers to vertex {}; expected 0..{}", t, s.triangles[t][c],
                         nv - 1));
    const double area =
        0.5 * (s.vertex(t, 1) - s.vertex(t, 0)).cross(s.vertex(t, 2) - s.vertex(t, 0)).norm();
    if (!(area > 0.0)) fail(fmt::format("triangle {} has zero area; expected > 0", t));
    if (!(std::abs(s.area_mm2[t] - area) <= 1e-9 * area))
      fail(fmt::format("triangle {} stores area {} mm^2 but its vertices give {} mm^2", t,
                       s.area_mm2[t], area));
    if (!s.thickness_mm.empty() && (!(s.thickness_mm[t] > 0.0) || !std::isfinite(s.thickness_mm[t])))
      fail(fmt::format("triangle {} has thickness {} mm; expected a finite value > 0", t,
                       s.thickness_mm[t]));
    // The gap is at most the spring length: the cartilage (h - g) is never negative.
    if (!s.initial_gap_mm.empty() &&
        (!std::isfinite(s.initial_gap_mm[t]) || !(s.initial_gap_mm[t] <= s.thickness_mm[t])))
      fail(fmt::format("triangle {} has initial gap {} mm with thickness {} mm; expected a finite "
                       "gap no larger than the thickness", t, s.initial_gap_mm[t], s.thickness_mm[t]));
    if (!finite(s.normal[t]) || std::abs(s.normal[t].norm() - 1.0) > 1e-9)
      fail(fmt::format("triangle {} normal has length {}; expected 1", t, s.normal[t].norm()));
  }
  if (!finite(head_center_mm) || !finite(pelvis_reference_mm))
    fail("head centre or pelvis reference point is not finite");
  if (!(head_radius_mm >= 0.0) || !std::isfinite(head_radius_mm))
    fail(fmt::format("head radius {} mm; expected a finite value >= 0", head_radius_mm));
  if (!hip_to_patient.allFinite()) fail("hip_frame is not finite");
  if (!mesh_kind.empty() && mesh_kind != "cartilage" && mesh_kind != "bone")
    fail("mesh kind \"" + mesh_kind + "\"; expected \"cartilage\", \"bone\" or none");
  const auto np = static_cast<std::int64_t>(pelvis_surface_mm.vertex_count());
  for (const auto& v : pelvis_surface_mm.vertices_mm)
    if (!finite(v)) fail("a pelvis surface vertex is not finite");
  for (std::size_t t = 0; t < pelvis_surface_mm.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c)
      if (pelvis_surface_mm.triangles[t][c] < 0 || pelvis_surface_mm.triangles[t][c] >= np)
        fail(fmt::format("pelvis surface triangle {} refers to vertex {}; expected 0..{}", t,
                         pelvis_surface_mm.triangles[t][c], np - 1));
  if (acetabular_opening && (!finite(*acetabular_opening) ||
                             std::abs(acetabular_opening->norm() - 1.0) > 1e-9))
    fail("the acetabular opening axis is not a unit vector");
}

}  // namespace coxa
