// Joint model from segmented surfaces: acetabulum mesh + femoral head (mesh or sphere).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/prepare.hpp"
#include "coxa/units.hpp"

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

// Sphere of the femoral head's articular surface: a first fit to every vertex, then a refit
// to the outermost vertex in each direction, so the bone side of a closed cartilage shell
// does not pull the radius inward.
SphereFit fit_head(const TriangleMesh& head) {
  const SphereFit first = fit_sphere(head.vertices_mm);
  constexpr int bins_theta = 36, bins_phi = 72;
  std::vector<int> best(bins_theta * bins_phi, -1);
  std::vector<double> best_r(best.size(), -1.0);
  for (std::size_t i = 0; i < head.vertices_mm.size(); ++i) {
    const Eigen::Vector3d d = head.vertices_mm[i] - first.center_mm;
    const double r = d.norm();
    if (!(r > 0)) continue;
    const double th = std::acos(std::clamp(d.z() / r, -1.0, 1.0));
    const double ph = std::atan2(d.y(), d.x()) + M_PI;
    const int b = std::min(bins_theta - 1, static_cast<int>(th / M_PI * bins_theta)) * bins_phi +
                  std::min(bins_phi - 1, static_cast<int>(ph / (2 * M_PI) * bins_phi));
    if (r > best_r[static_cast<std::size_t>(b)]) {
      best_r[static_cast<std::size_t>(b)] = r;
      best[static_cast<std::size_t>(b)] = static_cast<int>(i);
    }
  }
  std::vector<Eigen::Vector3d> outer;
  for (int i : best)
    if (i >= 0) outer.push_back(head.vertices_mm[static_cast<std::size_t>(i)]);
  return outer.size() >= 20 ? fit_sphere(outer) : first;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

JointModel prepare_from_meshes(const MeshPrepareInput& input, const JointSurfaceConfig& config,
                               PrepareReport* report_out) {
  validate_mesh(input.acetabulum, "acetabulum mesh");
  if (input.femoral_head.has_value() == input.head_sphere.has_value())
    throw ConfigError("prepare: give the femoral head either as a mesh or as a sphere, not both");
  PrepareReport report;
  const TriangleMesh acetabulum = mesh_to_lps(input.acetabulum, input.frame);
  std::optional<TriangleMesh> head_mesh;
  Eigen::Vector3d center;
  double radius;
  if (input.femoral_head) {
    validate_mesh(*input.femoral_head, "femoral head mesh");
    head_mesh = mesh_to_lps(*input.femoral_head, input.frame);
    const SphereFit fit = fit_head(*head_mesh);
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
  model.frame_fallback_reason = "surface meshes carry no pelvic landmarks";
  model.source_description = input.description;
  model.head_center_mm = Eigen::Vector3d::Zero();
  model.head_radius_mm = radius;
  model.pelvis_reference_mm = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d to_hip = model.hip_to_patient.topLeftCorner<3, 3>().transpose();

  std::vector<std::int32_t> vertex_map(acetabulum.vertex_count(), -1);
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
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
    std::optional<double> gap;
    if (head_index) {
      gap = head_index->first_hit(centroid, n, centroid, -1e9);
      if (!gap) gap = head_index->first_hit(centroid, n, centroid, -1e9, true);
    } else {
      gap = ray_sphere(centroid, n, center, radius, -1e9);
    }
    if (!gap) {
      ++report.no_head_below;
      continue;
    }
    if (!(*gap > 0.0) || *gap > config.max_gap_mm) {
      ++report.gap_out_of_range;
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
    model.surface.thickness_mm.push_back(*gap);
    normal_sum += to_hip * n;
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
  report.opening_lateral_component = s.size() ? normal_sum.normalized().x() : 0.0;
  if (report.opening_lateral_component < -0.3)
    spdlog::warn("the acetabulum opens medially in the hip frame (mean spring normal lateral "
                 "component {:.2f}); is --side {} right?",
                 report.opening_lateral_component, to_string(input.side));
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
