// Coverage per fragment pose from two precomputed spherical depth maps (pose_coverage.hpp).
#include "coxa/pose_coverage.hpp"

#include "geometry/coverage_measures.hpp"
#include "geometry/mesh_depth.hpp"
#include "osteotomy/fragment_clearance.hpp"
#include "pose/pose_coverage_view.hpp"
#include "pose/sweep_tables.hpp"
#include "sweep/parallel_for.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/units.hpp"

namespace coxa {

namespace {

constexpr double kMaxCalibrationDeg = 5.0;
// The extrusion index moves with the LCE's rim: about 50 sin(5 deg) / 1 ~ 4.4 % per 5 degrees
// of edge, so the same "different rim, not a label bias" bound in percent.
constexpr double kMaxCalibrationPct = 5.0;

// The shared code's degree constant is units.hpp's (it cannot include <numbers>).
static_assert(detail::coverage_deg_per_rad == deg_per_rad);

detail::Vec3 to_vec3(const Eigen::Vector3d& d) { return {d.x(), d.y(), d.z()}; }

// Fills both maps bin by bin, depths(it, ip) -> {fixed, fragment}, the rows of theta spread over
// the cores (each bin's ray is independent, so the maps are the same on any number of threads:
// the setup of every sweep waits on this); returns the bins with a fragment depth.
template <typename Depths>
std::int64_t fill_maps(std::int64_t n_theta, std::int64_t n_phi, std::vector<float>& fixed,
                       std::vector<float>& fragment, const Depths& depths) {
  std::vector<std::int64_t> hits(static_cast<std::size_t>(n_theta), 0);
  sweep::parallel_for(static_cast<std::size_t>(n_theta), 0, [&](std::size_t row) {
    const auto it = static_cast<std::int64_t>(row);
    for (std::int64_t ip = 0; ip < n_phi; ++ip) {
      const auto b = static_cast<std::size_t>(it * n_phi + ip);
      const auto [f, g] = depths(it, ip);
      fixed[b] = f;
      fragment[b] = g;
      hits[row] += g > 0;
    }
  });
  std::int64_t total = 0;
  for (std::int64_t h : hits) total += h;
  return total;
}


}  // namespace

void PoseCoverage::allocate_maps(const JointModel& model, const Fragment& fragment,
                                 const JointSurfaceConfig& config, double bin_deg) {
  bin_deg_ = bin_deg;
  head_radius_ = model.head_radius_mm;
  max_gap_ = config.max_gap_mm;
  cut_center_ = fragment.cut.center_mm - model.head_center_mm;
  if (!(bin_deg > 0.0 && bin_deg <= 10.0))
    throw ConfigError(fmt::format("coverage bin of {} degrees; expected (0, 10]", bin_deg));
  if (!(model.head_radius_mm > 0.0))
    throw InputError("the joint model has no femoral head radius; cannot measure coverage");
  // Bins centred on multiples of the bin, so the coronal and sagittal planes of the centre-edge
  // scans (phi = 0, 90, 180, 270) run along bin centres: the rim often crosses the sagittal
  // plane at a grazing angle, where a half-bin shift in phi moves the ACE by degrees.
  n_theta_ = static_cast<std::int64_t>(std::ceil(180.0 / bin_deg - 1e-9));
  n_phi_ = 2 * n_theta_;
  inv_bin_rad_ = static_cast<double>(n_theta_) / std::numbers::pi;  // theta and phi bins are equal
  ++n_theta_;                                          // rows 0 (the pole) .. 180 degrees
  fixed_.assign(static_cast<std::size_t>(n_theta_ * n_phi_), -1.0f);
  fragment_.assign(fixed_.size(), -1.0f);
}

Eigen::Vector3d PoseCoverage::bin_direction(std::int64_t it, std::int64_t ip) const {
  const double bin = 1.0 / inv_bin_rad_;
  const double th = static_cast<double>(it) * bin, ph = static_cast<double>(ip) * bin;
  return Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
}

PoseCoverage::PoseCoverage(const JointModel& model, const LabelVolume& labels,
                           const Fragment& fragment, const JointSurfaceConfig& config,
                           double bin_deg) {
  allocate_maps(model, fragment, config, bin_deg);
  const VolumeGeometry& g = labels.geometry;
  if (labels.data.size() != static_cast<std::size_t>(g.voxel_count()))
    throw InputError("the label volume's data does not match its dimensions");

  // Rays in index space: x(r) = x0 + r a, so a step costs three adds (nearest-voxel labels).
  const Eigen::Matrix3d hip_to_lps = model.hip_to_patient.topLeftCorner<3, 3>();
  const Eigen::Vector3d c_lps = model.hip_to_patient.block<3, 1>(0, 3);
  const Eigen::Vector3d x0 = g.to_index(hip_to_lps * model.head_center_mm + c_lps);
  // From inside the depths covers_head() accepts to beyond them.
  const double r_lo = std::min(0.9 * head_radius_, head_radius_ - coverage_overlap_tolerance_mm - 0.5),
               r_hi = head_radius_ + max_gap_ + 3.0;
  const double step = 0.3 * g.spacing_mm.minCoeff();
  const int n_steps = static_cast<int>(std::ceil((r_hi - r_lo) / step)) + 1;
  const std::int64_t fragment_hits = fill_maps(n_theta_, n_phi_, fixed_, fragment_, [&](std::int64_t it, std::int64_t ip) {
    const Eigen::Vector3d d = bin_direction(it, ip);
    const Eigen::Vector3d a = (g.direction.transpose() * (hip_to_lps * d)).cwiseQuotient(g.spacing_mm);
    float r_fixed = -1.0f, r_fragment = -1.0f;
    for (int s = 0; s < n_steps && (r_fixed < 0 || r_fragment < 0); ++s) {
      const double r = r_lo + s * step;
      const Eigen::Vector3d x = x0 + r * a;
      const auto i = static_cast<std::int64_t>(std::lround(x.x())),
                 j = static_cast<std::int64_t>(std::lround(x.y())),
                 k = static_cast<std::int64_t>(std::lround(x.z()));
      if (!g.inside(i, j, k)) continue;
      const std::uint8_t l = labels.data[static_cast<std::size_t>(g.index(i, j, k))];
      if (l == label_pelvis && r_fixed < 0) r_fixed = static_cast<float>(r);
      if (l == label_fragment && r_fragment < 0) r_fragment = static_cast<float>(r);
    }
    return std::pair<float, float>{r_fixed, r_fragment};
  });
  finish_maps(fragment_hits, "no fragment voxel (label 3) faces the femoral head: pass the label "
                             "volume after cut_fragment");

  // The rim calibration (see the header): the model's sub-voxel pre-operative angles minus the
  // label maps' at the unmoved pose.
  if (model.coverage) {
    const Coverage raw = label_coverage(Pose{});
    // Beyond kMaxCalibrationDeg the two measures disagree on which rim they see (not a label
    // bias): leave the label angles as they are.
    auto diff = [](double refined, double label, double bound = kMaxCalibrationDeg) {
      const double d = refined - label;
      return std::isfinite(d) && std::abs(d) <= bound ? d : 0.0;
    };
    offset_.lce_deg = diff(model.coverage->lce_deg, raw.lce_deg);
    offset_.ace_deg = diff(model.coverage->ace_deg, raw.ace_deg);
    offset_.acetabular_index_deg =
        diff(model.coverage->acetabular_index_deg, raw.acetabular_index_deg);
    offset_.extrusion_index_pct =
        diff(model.coverage->extrusion_index_pct, raw.extrusion_index_pct, kMaxCalibrationPct);
    offset_.acetabular_version_deg =
        diff(model.coverage->acetabular_version_deg, raw.acetabular_version_deg);
  }
}

PoseCoverage::PoseCoverage(const JointModel& model, const Fragment& fragment,
                           const JointSurfaceConfig& config, double bin_deg) {
  allocate_maps(model, fragment, config, bin_deg);
  const TriangleMesh& surface = model.pelvis_surface_mm;
  if (surface.triangle_count() == 0)
    throw InputError("the joint model has no pelvis surface (/model/pelvis_surface) and no label "
                     "volume; cannot measure coverage per pose");
  if (fragment.pelvis_triangle_moves.size() != surface.triangle_count())
    throw InputError(fmt::format(
        "the fragment marks {} pelvis-surface triangles but the model's pelvis surface has {}: "
        "cut the fragment from this model (cut_fragment)",
        fragment.pelvis_triangle_moves.size(), surface.triangle_count()));
  // The surface split into its fixed part and the fragment, each indexed about the head centre.
  TriangleMesh fixed_part, fragment_part;
  fixed_part.vertices_mm = fragment_part.vertices_mm = surface.vertices_mm;
  for (std::size_t t = 0; t < surface.triangle_count(); ++t)
    (fragment.pelvis_triangle_moves[t] ? fragment_part : fixed_part)
        .triangles.push_back(surface.triangles[t]);
  const Eigen::Vector3d c = model.head_center_mm;
  const DirectionalIndex fixed_index(fixed_part, c), fragment_index(fragment_part, c);
  const std::int64_t fragment_hits = fill_maps(n_theta_, n_phi_, fixed_, fragment_, [&](std::int64_t it, std::int64_t ip) {
    const Eigen::Vector3d d = bin_direction(it, ip);
    return std::pair<float, float>{static_cast<float>(detail::mesh_depth(fixed_index, c, d)),
                                   static_cast<float>(detail::mesh_depth(fragment_index, c, d))};
  });
  finish_maps(fragment_hits, "no triangle of the fragment's pelvis surface faces the femoral head");
  // No calibration (offset_ stays zero): see the header.
}

void PoseCoverage::finish_maps(std::int64_t fragment_hits, const char* no_fragment_message) {
  if (fragment_hits == 0) throw InputError(no_fragment_message);

  // The shell for the map-back of an off-centre pose: where the fragment's articular surface
  // lies, the median fragment depth over the covering range.
  std::vector<float> articular;
  for (float r : fragment_)
    if (covers_head(r, head_radius_, max_gap_)) articular.push_back(r);
  if (articular.empty()) {
    r_shell_ = head_radius_ + 0.5 * max_gap_;
  } else {
    const auto mid = articular.begin() + static_cast<std::ptrdiff_t>(articular.size() / 2);
    std::nth_element(articular.begin(), mid, articular.end());
    r_shell_ = *mid;
  }

  // The fixed depth along each direction of measure_coverage's area grid, looked up once: a
  // pose only moves the fragment.
  const detail::CoverageGrid& g = detail::coverage_grid();
  grid_fixed_.resize(g.size());
  const detail::PoseCoverageView v = view();
  for (std::size_t e = 0; e < g.size(); ++e)
    grid_fixed_[e] = fixed_[static_cast<std::size_t>(
        detail::coverage_bin(v, {g.dirs[3 * e], g.dirs[3 * e + 1], g.dirs[3 * e + 2]}))];
  grid_clearance_deg_ = detail::fragment_clearance_deg(fragment_, n_theta_, n_phi_, 1.0 / inv_bin_rad_, g);
}

detail::PoseCoverageView PoseCoverage::view() const {
  detail::PoseCoverageView v;
  v.fixed = fixed_.data();
  v.fragment = fragment_.data();
  v.grid_fixed = grid_fixed_.data();
  v.grid_clearance_deg = grid_clearance_deg_.empty() ? nullptr : grid_clearance_deg_.data();
  const detail::CoverageGrid& g = detail::coverage_grid();
  v.grid = g.view();
  v.n_theta = n_theta_;
  v.n_phi = n_phi_;
  v.inv_bin_rad = inv_bin_rad_;
  v.head_radius_mm = head_radius_;
  v.max_gap_mm = max_gap_;
  v.shell_radius_mm = r_shell_;
  v.cut_center_mm = to_vec3(cut_center_);
  v.lce_offset_deg = offset_.lce_deg;
  v.ace_offset_deg = offset_.ace_deg;
  v.acetabular_index_offset_deg = offset_.acetabular_index_deg;
  v.extrusion_index_offset_pct = offset_.extrusion_index_pct;
  v.acetabular_version_offset_deg = offset_.acetabular_version_deg;
  return v;
}

// The adapters: the pose as the kernels receive it (pose_transform), then the shared code.
double PoseCoverage::depth(const Pose& pose, const Eigen::Vector3d& d) const {
  return depth_function(pose)(d);
}

AcetabularDepth PoseCoverage::depth_function(const Pose& pose) const {
  double r9[9], t3[3];
  pose_transform(pose, r9, t3);
  const detail::PoseCoverageView v = view();
  const detail::CoverageMove m = detail::coverage_move(v, r9, t3);
  return [v, m](const Eigen::Vector3d& d) { return detail::coverage_depth(v, m, to_vec3(d)); };
}

Coverage PoseCoverage::at(const Pose& pose) const {
  double r9[9], t3[3];
  pose_transform(pose, r9, t3);
  return detail::to_coverage(detail::pose_coverage(view(), r9, t3));
}

Coverage PoseCoverage::label_coverage(const Pose& pose) const {
  double r9[9], t3[3];
  pose_transform(pose, r9, t3);
  return detail::to_coverage(detail::pose_label_coverage(view(), r9, t3));
}

}  // namespace coxa
