// Joint model from segmented surfaces: acetabulum mesh + femoral head (mesh or sphere).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "coxa/coverage.hpp"
#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/prepare.hpp"
#include "coxa/units.hpp"
#include "geometry/mesh_prepare_detail.hpp"

namespace coxa {

namespace {

Eigen::Vector3d to_lps(const Eigen::Vector3d& p, MeshFrame frame) {
  return frame == MeshFrame::ras ? Eigen::Vector3d(-p.x(), -p.y(), p.z()) : p;
}

TriangleMesh mesh_to_lps(const TriangleMesh& in, MeshFrame frame) {
  TriangleMesh out = in;
  for (auto& v : out.vertices_mm) v = to_lps(v, frame);
  return out;
}

// The hits of the line o + t d with a mesh for t in (t_from, t_to], nearest first, from the
// index's bins around `probe` (a hit on an edge that two triangles share counts once).
// `exhaustive` tests every triangle (for lines that leave the probe's bins: an oblique spring's
// hits lie degrees away from its centroid's direction).
std::vector<double> hits_along(const DirectionalIndex& index, const Eigen::Vector3d& o,
                               const Eigen::Vector3d& d, const Eigen::Vector3d& probe,
                               double t_from, double t_to, bool exhaustive = false) {
  std::vector<double> hits;
  double t = t_from;
  for (int i = 0; i < 8; ++i) {
    const auto h = index.first_hit(o, d, probe, t, exhaustive);
    if (!h || *h > t_to) break;
    hits.push_back(*h);
    t = *h + 1e-6;
  }
  return hits;
}

// A spring's length h and, for cartilage layers, its articular gap and the two layers.
struct SpringLength {
  enum Outcome { kept, no_head_below, out_of_range, no_bone_side } outcome = kept;
  double h = 0, gap = 0, acetabular_layer = 0, femoral_layer = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The acetabular mesh's triangles with a corner within pelvis_surface_radius_mm of the head
// centre, in the hip frame: all that coverage and the osteotomy reach, and a whole pelvis's
// mesh would otherwise make the model file several times larger.
TriangleMesh pelvis_surface_near_head(const TriangleMesh& mesh, const Eigen::Vector3d& center,
                                      const Eigen::Matrix3d& to_hip) {
  TriangleMesh out;
  std::vector<std::int32_t> map(mesh.vertex_count(), -1);
  const double r2 = pelvis_surface_radius_mm * pelvis_surface_radius_mm;
  for (const auto& tri : mesh.triangles) {
    bool near = false;
    for (int k = 0; k < 3; ++k)
      near = near || (mesh.vertices_mm[static_cast<std::size_t>(tri[k])] - center).squaredNorm() <= r2;
    if (!near) continue;
    std::array<std::int32_t, 3> t{};
    for (int k = 0; k < 3; ++k) {
      auto& m = map[static_cast<std::size_t>(tri[k])];
      if (m < 0) {
        m = static_cast<std::int32_t>(out.vertices_mm.size());
        out.vertices_mm.push_back(to_hip * (mesh.vertices_mm[static_cast<std::size_t>(tri[k])] - center));
      }
      t[k] = m;
    }
    out.triangles.push_back(t);
  }
  return out;
}

const char* to_text(MeshFrame f) { return f == MeshFrame::ras ? "ras" : "lps"; }

}  // namespace

MeshKind mesh_kind_from_string(const std::string& text) {
  if (text == "cartilage") return MeshKind::cartilage;
  if (text == "bone") return MeshKind::bone;
  throw ConfigError("--mesh-kind '" + text + "' is not known; expected 'cartilage' (closed cartilage "
                    "layers) or 'bone' (subchondral bone surfaces)");
}
std::string to_string(MeshKind kind) { return kind == MeshKind::cartilage ? "cartilage" : "bone"; }

JointModel prepare_from_meshes(const MeshPrepareInput& input, const JointSurfaceConfig& config,
                               PrepareReport* report_out) {
  validate_mesh(input.acetabulum, "acetabulum mesh");
  if (input.femoral_head.has_value() == input.head_sphere.has_value())
    throw ConfigError("prepare: give the femoral head either as a mesh or as a sphere, not both");
  const bool cartilage = input.kind == MeshKind::cartilage;
  if (cartilage && !input.femoral_head)
    throw ConfigError("prepare: --mesh-kind cartilage needs the femoral cartilage layer as a mesh "
                      "(--femoral-head MESH): a sphere has no bone side to measure the spring to");
  PrepareReport report;
  const TriangleMesh acetabulum = mesh_to_lps(input.acetabulum, input.frame);
  std::optional<TriangleMesh> head_mesh;
  Eigen::Vector3d center;
  double radius;
  if (input.femoral_head) {
    validate_mesh(*input.femoral_head, "femoral head mesh");
    head_mesh = mesh_to_lps(*input.femoral_head, input.frame);
    const SphereFit fit = cartilage ? detail::fit_cartilage_head(*head_mesh)
                                    : detail::fit_bone_head(*head_mesh, acetabulum, config.max_gap_mm);
    center = fit.center_mm;
    radius = fit.radius_mm;
    report.head_fit_rms_mm = fit.rms_residual_mm;
    if (!(radius > 5.0 && radius < 60.0))
      throw InputError(fmt::format("femoral head mesh: fitted sphere radius {:.1f} mm; expected "
                                   "a femoral head of 5-60 mm radius (is it the right file, in mm?)",
                                   radius));
  } else {
    center = to_lps(input.head_sphere->center_mm, input.frame);
    radius = input.head_sphere->radius_mm;
    if (!(radius > 0.0) || !std::isfinite(radius) || !center.allFinite())
      throw ConfigError(fmt::format("--head-sphere radius {} mm; expected a finite value > 0",
                                    radius));
  }

  const std::size_t m = acetabulum.triangle_count();
  report.input_triangles = m;
  const DirectionalIndex occluders(acetabulum, center);
  std::optional<DirectionalIndex> head_index;
  if (head_mesh) head_index.emplace(*head_mesh, center);
  const double cos_max = std::cos(deg_to_rad(config.max_normal_angle_deg));

  JointModel model;
  model.side = input.side;
  model.hip_to_patient = hip_frame_from_patient_axes(center, input.side);
  model.frame_source = "patient_axes";
  model.frame_fallback_reason =
      "surface meshes carry no pelvic landmarks (the acetabular rim checks the file's axes)";
  model.mesh_kind = to_string(input.kind);
  model.source_description = input.description;
  model.head_center_mm = Eigen::Vector3d::Zero();
  model.head_radius_mm = radius;
  model.pelvis_reference_mm = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d to_hip = model.hip_to_patient.topLeftCorner<3, 3>().transpose();

  std::vector<std::int32_t> vertex_map(acetabulum.vertex_count(), -1);
  std::vector<double> gaps, acetabular_layers, femoral_layers;
  // The spring's length along n from the triangle's centroid c. bone: to the femoral surface
  // (h); the bones' surfaces overlapping there (a hit behind c) is out of range. cartilage: c is
  // on the acetabular layer's articular side; behind it (along -n) lies its bone side, at the
  // acetabular layer's thickness a; ahead the line enters the femoral layer at the articular
  // gap g (< 0 where the layers overlap) and leaves it at its bone side t_b: h = a + t_b.
  const auto spring_length = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& n) {
    SpringLength r;
    if (!head_index) {
      const auto t = ray_sphere(c, n, center, radius, -1e9);
      if (!t) r.outcome = SpringLength::no_head_below;
      else if (!(*t > 0.0) || *t > config.max_gap_mm) r.outcome = SpringLength::out_of_range;
      r.h = t.value_or(0.0);
      return r;
    }
    if (!cartilage) {
      std::vector<double> hits = hits_along(*head_index, c, n, c, -config.max_gap_mm, config.max_gap_mm);
      if (hits.empty()) {
        const auto t = head_index->first_hit(c, n, c, -config.max_gap_mm, true);
        if (t && *t <= config.max_gap_mm) hits.push_back(*t);
      }
      if (hits.empty()) r.outcome = SpringLength::no_head_below;
      else if (!(hits.front() > 0.0)) r.outcome = SpringLength::out_of_range;
      r.h = hits.empty() ? 0.0 : hits.front();
      return r;
    }
    std::vector<double> behind = hits_along(occluders, c, -n, c, 1e-6, config.max_gap_mm);
    if (behind.empty()) behind = hits_along(occluders, c, -n, c, 1e-6, config.max_gap_mm, true);
    if (behind.empty()) {
      r.outcome = SpringLength::no_bone_side;
      return r;
    }
    r.acetabular_layer = behind.front();
    const double reach = config.max_gap_mm + 2.0 * radius;
    std::vector<double> ahead = hits_along(*head_index, c, n, c, -r.acetabular_layer, reach);
    if (ahead.size() < 2) ahead = hits_along(*head_index, c, n, c, -r.acetabular_layer, reach, true);
    if (ahead.size() < 2) {
      r.outcome = SpringLength::no_head_below;
      return r;
    }
    r.gap = ahead[0];
    r.femoral_layer = ahead[1] - ahead[0];
    r.h = r.acetabular_layer + ahead[1];
    // An articular gap wider than max_gap_mm is not the joint; the femoral layer's bone side
    // at or behind c (the acetabular surface inside the femoral bone) is not a joint either.
    if (r.gap > config.max_gap_mm || !(ahead[1] > 0.0)) r.outcome = SpringLength::out_of_range;
    return r;
  };
  for (std::size_t t = 0; t < m; ++t) {
    const auto& tri = acetabulum.triangles[t];
    const Eigen::Vector3d a = acetabulum.vertices_mm[static_cast<std::size_t>(tri[0])];
    const Eigen::Vector3d b = acetabulum.vertices_mm[static_cast<std::size_t>(tri[1])];
    const Eigen::Vector3d c = acetabulum.vertices_mm[static_cast<std::size_t>(tri[2])];
    const Eigen::Vector3d centroid = (a + b + c) / 3.0;
    const Eigen::Vector3d to_center = center - centroid;
    const double dist = to_center.norm();
    // The side facing the head: nothing of the acetabular mesh between centre and triangle.
    const Eigen::Vector3d ray = -to_center / dist;
    const auto blocker = occluders.first_hit(center, ray, centroid, 0.0);
    if (blocker && *blocker < dist * (1.0 - 1e-6)) {
      ++report.hidden_from_head;
      continue;
    }
    Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    if (n.dot(to_center) < 0) n = -n;  // orient toward the head whatever the winding
    if (n.dot(to_center / dist) < cos_max) {
      ++report.oblique;
      continue;
    }
    const SpringLength len = spring_length(centroid, n);
    if (len.outcome != SpringLength::kept) {
      ++(len.outcome == SpringLength::no_head_below ? report.no_head_below
         : len.outcome == SpringLength::no_bone_side ? report.no_bone_side
                                                      : report.gap_out_of_range);
      continue;
    }
    std::array<std::int32_t, 3> out_tri{};
    for (int k = 0; k < 3; ++k) {
      auto& mapped = vertex_map[static_cast<std::size_t>(tri[k])];
      if (mapped < 0) {
        mapped = static_cast<std::int32_t>(model.surface.vertices_mm.size());
        model.surface.vertices_mm.push_back(
            to_hip * (acetabulum.vertices_mm[static_cast<std::size_t>(tri[k])] - center));
      }
      out_tri[k] = mapped;
    }
    model.surface.triangles.push_back(out_tri);
    model.surface.thickness_mm.push_back(len.h);
    if (cartilage) {
      model.surface.initial_gap_mm.push_back(len.gap);
      gaps.push_back(len.gap);
      acetabular_layers.push_back(len.acetabular_layer);
      femoral_layers.push_back(len.femoral_layer);
    }
  }
  // Normals and areas from the hip-frame vertices (the mirror of a left hip flips windings).
  JointSurface& s = model.surface;
  for (std::size_t t = 0; t < s.size(); ++t) {
    const Eigen::Vector3d a = s.vertex(t, 0), b = s.vertex(t, 1), c = s.vertex(t, 2);
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    Eigen::Vector3d n = cr.normalized();
    if (n.dot(model.head_center_mm - (a + b + c) / 3.0) < 0) n = -n;
    s.normal.push_back(n);
    s.area_mm2.push_back(0.5 * cr.norm());
  }
  report.springs = s.size();
  if (s.size() == 0)
    throw InputError(fmt::format(
        "acetabulum mesh: none of its {} triangles faces the femoral head within "
        "joint_surface.max_gap_mm = {} mm ({} hidden, {} oblique, {} without head below, {} gap "
        "out of range); check the files, their frame (--mesh-frame) and the head",
        m, config.max_gap_mm, report.hidden_from_head, report.oblique, report.no_head_below,
        report.gap_out_of_range));
  const Eigen::Vector3d opening = detail::acetabular_opening_axis(s);
  detail::check_anatomical_frame(
      s, opening, fmt::format("--side {} --mesh-frame {}", to_string(input.side), to_text(input.frame)));
  model.acetabular_opening = opening;
  report.inclination_deg = detail::radiographic_inclination_deg(opening);
  report.anteversion_deg = detail::radiographic_anteversion_deg(opening);
  // The seed's spherical cut is centred on the acetabular surface's sphere, as for a CT.
  if (s.vertices_mm.size() >= 8) {
    try {
      const SphereFit socket = fit_sphere(s.vertices_mm);
      model.acetabulum_center_mm = socket.center_mm;
      model.acetabulum_radius_mm = socket.radius_mm;
    } catch (const InputError&) {
      // A flat or tiny surface has no sphere: the cut is centred on the head instead.
    }
  }
  model.pelvis_surface_mm = pelvis_surface_near_head(acetabulum, center, to_hip);
  // Coverage from the mesh's rim, with the CT path's definitions (coverage.hpp).
  model.coverage = measure_mesh_coverage(model, config);
  if (cartilage) {
    report.gap_median_mm = median(gaps);
    report.acetabular_layer_median_mm = median(acetabular_layers);
    report.femoral_layer_median_mm = median(femoral_layers);
    double overlap = 0, total = 0;
    for (std::size_t t = 0; t < s.size(); ++t) {
      total += s.area_mm2[t];
      if (s.initial_gap_mm[t] < 0.0) overlap += s.area_mm2[t];
    }
    report.overlap_area_pct = total > 0 ? 100.0 * overlap / total : 0.0;
  }
  report.thickness_min_mm = *std::min_element(s.thickness_mm.begin(), s.thickness_mm.end());
  report.thickness_max_mm = *std::max_element(s.thickness_mm.begin(), s.thickness_mm.end());
  report.thickness_median_mm = median(s.thickness_mm);
  model.validate();
  if (report_out) *report_out = report;
  return model;
}

MeshPrepareInput analytic_hip_input(const AnalyticHip& hip) {
  // Right hip in LPS: lateral is -x, superior +z. The pole leans from superior toward medial.
  const double tilt = deg_to_rad(hip.tilt_deg);
  const Eigen::Vector3d pole(std::sin(tilt), 0.0, std::cos(tilt));  // +x = medial for a right hip
  MeshPrepareInput in;
  in.acetabulum = make_spherical_cap(Eigen::Vector3d::Zero(), hip.socket_radius_mm, pole,
                                     hip.half_angle_deg, hip.rings);
  in.head_sphere = HeadSphere{Eigen::Vector3d::Zero(), hip.head_radius_mm};
  in.side = Side::right;
  in.frame = MeshFrame::lps;
  in.description = fmt::format("analytic hip: socket radius {} mm, half-angle {} deg, tilt {} deg,"
                               " head radius {} mm",
                               hip.socket_radius_mm, hip.half_angle_deg, hip.tilt_deg,
                               hip.head_radius_mm);
  return in;
}

}  // namespace coxa
