// The acetabular opening axis from the spring surface's rim, and the anatomical frame checks
// made from it (mesh_prepare_detail.hpp).
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "coxa/error.hpp"
#include "coxa/units.hpp"
#include "geometry/mesh_prepare_detail.hpp"

namespace coxa::detail {

namespace {

// How far below the rim's outermost point (in angle from the socket's bottom) a boundary
// vertex may lie and still count as rim: the lunate surface's inner edge around the fossa and
// the notch lie 40 degrees and more deeper, so they stay out of the plane fit.
constexpr double kRimBandDeg = 25.0;
// A component of the opening axis is judged wrong only beyond this (about 6 degrees past the
// plane it should not cross): a hip's socket opens 25-70 degrees from vertical (components of
// 0.4 and more), so a reversed axis lands far beyond it, while synthetic sockets that open
// straight down (the closed-form caps) stay legal models.
constexpr double kAxisTolerance = 0.1;

Eigen::Vector3d mean_normal(const JointSurface& s) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (std::size_t t = 0; t < s.size(); ++t) m += s.area_mm2[t] * s.normal[t];
  return m.normalized();
}

}  // namespace

Eigen::Vector3d acetabular_opening_axis(const JointSurface& s) {
  // The normals point from the socket toward the head: their mean points out of the socket. It
  // orients the rim plane and is the answer when the rim cannot be fitted.
  const Eigen::Vector3d out = mean_normal(s);
  std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
  for (const auto& t : s.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = t[k], b = t[(k + 1) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<std::int32_t> boundary;
  for (const auto& [e, n] : edges)
    if (n == 1) {
      boundary.push_back(e.first);
      boundary.push_back(e.second);
    }
  std::sort(boundary.begin(), boundary.end());
  boundary.erase(std::unique(boundary.begin(), boundary.end()), boundary.end());
  // Angle of each boundary vertex from the socket's bottom (-out), seen from the head centre.
  std::vector<double> angle(boundary.size());
  double widest = 0;
  for (std::size_t i = 0; i < boundary.size(); ++i) {
    const Eigen::Vector3d d = s.vertices_mm[static_cast<std::size_t>(boundary[i])].normalized();
    angle[i] = rad_to_deg(std::acos(std::clamp(-d.dot(out), -1.0, 1.0)));
    widest = std::max(widest, angle[i]);
  }
  std::vector<Eigen::Vector3d> rim;
  for (std::size_t i = 0; i < boundary.size(); ++i)
    if (angle[i] >= widest - kRimBandDeg) rim.push_back(s.vertices_mm[static_cast<std::size_t>(boundary[i])]);
  if (rim.size() < 6) return out;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : rim) mean += p;
  mean /= static_cast<double>(rim.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : rim) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  // A rim that is not spread in two directions (a strip) defines no plane.
  if (!(eig.eigenvalues()(1) > 4.0 * eig.eigenvalues()(0))) return out;
  Eigen::Vector3d axis = eig.eigenvectors().col(0);
  return axis.dot(out) < 0 ? Eigen::Vector3d(-axis) : axis;
}

void check_anatomical_frame(const JointSurface& s, const Eigen::Vector3d& a,
                            const std::string& frame_text) {
  if (!(a.x() > -kAxisTolerance))
    throw InputError(fmt::format(
        "acetabulum mesh: the socket opens medially in the hip frame of {} (its rim's axis has a "
        "lateral component of {:.2f}; a hip's opens laterally, 0.3-0.9): the left-right axis looks "
        "reversed - the meshes are of the other hip (pass the other --side), mirrored, or written "
        "in the other frame (--mesh-frame ras for RAS files such as Slicer's, lps for DICOM's)",
        frame_text, a.x()));
  if (!(a.z() < kAxisTolerance))
    throw InputError(fmt::format(
        "acetabulum mesh: the socket opens superiorly in the hip frame of {} (its rim's axis has a "
        "superior component of {:.2f}; a hip's opens inferiorly): the superior axis looks "
        "reversed - the meshes are upside down; coxa expects +z superior (LPS and RAS alike)",
        frame_text, a.z()));
  // The fossa: the surface's deepest point along the opening axis. The head centre (the origin)
  // lies lateral of it in every hip, whatever the socket's inclination.
  std::size_t deepest = 0;
  double depth = -1e300;
  for (std::size_t t = 0; t < s.size(); ++t) {
    const double d = -s.centroid(t).dot(a);
    if (d > depth) depth = d, deepest = t;
  }
  const Eigen::Vector3d fossa = s.centroid(deepest);
  if (!(fossa.x() < kAxisTolerance * fossa.norm()))
    throw InputError(fmt::format(
        "acetabulum mesh: the femoral head centre lies {:.1f} mm medial of the acetabular fossa in "
        "the hip frame of {}; in a hip it lies lateral of it: check --side and --mesh-frame, and "
        "that the femoral head mesh is of the same hip",
        fossa.x(), frame_text));
}

double radiographic_inclination_deg(const Eigen::Vector3d& a) {
  return rad_to_deg(std::atan2(a.x(), -a.z()));
}
double radiographic_anteversion_deg(const Eigen::Vector3d& a) {
  return rad_to_deg(std::asin(std::clamp(a.y(), -1.0, 1.0)));
}

}  // namespace coxa::detail
