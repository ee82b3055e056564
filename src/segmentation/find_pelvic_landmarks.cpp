// find_pelvic_landmarks: the steps are listed in find_pelvic_landmarks.hpp; the building blocks
// are in pelvic_landmarks_detail.hpp.
#include "coxa/find_pelvic_landmarks.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "coxa/units.hpp"
#include "segmentation/pelvic_landmarks_detail.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa {

namespace {

using namespace seg;

// The skeleton: components this large. Smaller ones are skin markers, calcified plaques, most
// contrast-filled vessels and bowel loops, the bones of a hand; larger loose things (a forearm,
// a long loop of contrast) are kept out by the acetabular roof test.
constexpr double min_component_mm3 = 20'000;

// The acetabular roof over a head: bone 28-45 mm from its centre within 60 deg of superior. A
// femoral head's own bone reaches at most its radius (under 30 mm); should a large head reach
// the shell, its femur is kept out of the regions anyway.
constexpr double roof_inner_mm = 28, roof_outer_mm = 45, roof_cone_deg = 60;
constexpr double min_roof_mm3 = 200;

// The search regions in the frame of the two heads (origin midway between them, x toward the
// patient's left along the line through them, z superior, y posterior), in mm or in units of
// half the distance between the heads (about 80-105 mm in adults). An ASIS lies lateral of its
// hip centre and some 50-100 mm above it; the pubic tubercles lie 20-30 mm either side of the
// midline, about level with the hip centres.
constexpr double asis_lateral_min = 0.5, asis_lateral_max = 2.0;  // x / half
constexpr double asis_above_min_mm = 30, asis_above_max_mm = 150;  // z
constexpr double pubic_lateral_max = 0.45;                         // |x| / half
constexpr double pubic_above_min_mm = -80, pubic_above_max_mm = 30;

std::string mm(const Eigen::Vector3d& p) {
  return fmt::format("({:.1f}, {:.1f}, {:.1f})", p.x(), p.y(), p.z());
}

// The field of view's extent along the patient's left-right axis (voxel faces, not centres).
double lps_width_mm(const VolumeGeometry& g) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d ijk((c & 1) ? static_cast<double>(g.dims[0]) - 0.5 : -0.5,
                              (c & 2) ? static_cast<double>(g.dims[1]) - 0.5 : -0.5,
                              (c & 4) ? static_cast<double>(g.dims[2]) - 0.5 : -0.5);
    const double x = g.to_lps(ijk).x();
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  return hi - lo;
}

// The frame of the two heads: columns x (toward the left head), y (posterior), z (superior).
struct HipPairFrame {
  Eigen::Vector3d origin;
  Eigen::Matrix3d axes;
  double half_mm;
  Eigen::Vector3d local(const Eigen::Vector3d& p) const { return axes.transpose() * (p - origin); }
};

HipPairFrame pair_frame(const FemoralHeadPair& heads) {
  HipPairFrame f;
  f.origin = 0.5 * (heads.right_mm + heads.left_mm);
  const Eigen::Vector3d x = (heads.left_mm - heads.right_mm).normalized();
  const Eigen::Vector3d z = (Eigen::Vector3d::UnitZ() - x.z() * x).normalized();
  f.axes.col(0) = x;
  f.axes.col(1) = z.cross(x);
  f.axes.col(2) = z;
  f.half_mm = 0.5 * (heads.left_mm - heads.right_mm).norm();
  return f;
}

// Calls fn(component, i, j, k) for every bone voxel in the index box [lo, hi].
template <typename Fn>
void for_bone_in_box(const BoneComponents& bone, const Index3& lo, const Index3& hi, Fn&& fn) {
  const std::int64_t n1 = bone.grid.n[1];
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
      const auto r = static_cast<std::size_t>(j + n1 * k);
      for (std::uint32_t u = bone.runs.row_begin[r]; u < bone.runs.row_begin[r + 1]; ++u) {
        const std::int64_t i0 = std::max<std::int64_t>(bone.runs.begin[u], lo[0]);
        const std::int64_t i1 = std::min<std::int64_t>(bone.runs.end[u], hi[0] + 1);
        for (std::int64_t i = i0; i < i1; ++i) fn(bone.labels.of_run[u], i, j, k);
      }
    }
}

// The index box holding an LPS ball, clipped to the grid.
void ball_box(const VolumeGeometry& g, const Eigen::Vector3d& c, double r, Index3& lo, Index3& hi) {
  const Eigen::Vector3d ci = g.to_index(c);
  for (int a = 0; a < 3; ++a) {
    const double reach = r / g.spacing_mm[a];  // direction columns are unit vectors
    lo[static_cast<std::size_t>(a)] =
        std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(ci[a] - reach)), 0, g.dims[static_cast<std::size_t>(a)] - 1);
    hi[static_cast<std::size_t>(a)] =
        std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(ci[a] + reach)), 0, g.dims[static_cast<std::size_t>(a)] - 1);
  }
}

// Per component: does it hold an acetabular roof over either head?
std::vector<std::uint8_t> pelvic_components(const BoneComponents& bone, const VolumeGeometry& g,
                                            const std::vector<std::uint8_t>& skeletal,
                                            const HipPairFrame& frame,
                                            const FemoralHeadPair& heads) {
  std::vector<double> roof_mm3(bone.labels.count, 0.0);
  const double voxel_mm3 = g.spacing_mm.prod();
  const double cos_cone = std::cos(deg_to_rad(roof_cone_deg));
  const Eigen::Vector3d up = frame.axes.col(2);
  for (const Eigen::Vector3d& c : {heads.right_mm, heads.left_mm}) {
    Index3 lo{}, hi{};
    ball_box(g, c, roof_outer_mm, lo, hi);
    for_bone_in_box(bone, lo, hi, [&](std::uint32_t comp, std::int64_t i, std::int64_t j, std::int64_t k) {
      const Eigen::Vector3d d = g.to_lps(Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j),
                                                         static_cast<double>(k))) - c;
      const double r = d.norm();
      if (r >= roof_inner_mm && r <= roof_outer_mm && d.dot(up) >= cos_cone * r)
        roof_mm3[comp] += voxel_mm3;
    });
  }
  std::vector<std::uint8_t> keep(bone.labels.count, 0);
  for (std::size_t c = 0; c < keep.size(); ++c) keep[c] = skeletal[c] && roof_mm3[c] >= min_roof_mm3;
  return keep;
}

RegionPoints region_points(const BoneComponents& bone, const VolumeGeometry& g,
                           const std::vector<std::uint8_t>& pelvic, const HipPairFrame& frame) {
  RegionPoints regions;
  const double h = frame.half_mm;
  for_bone_in_box(bone, {0, 0, 0}, {g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1},
                  [&](std::uint32_t comp, std::int64_t i, std::int64_t j, std::int64_t k) {
                    if (!pelvic[comp]) return;
                    const Eigen::Vector3d p = g.to_lps(Eigen::Vector3d(
                        static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
                    const Eigen::Vector3d q = frame.local(p);
                    const double side = std::abs(q.x()) / h;
                    if (q.z() >= asis_above_min_mm && q.z() <= asis_above_max_mm &&
                        side >= asis_lateral_min && side <= asis_lateral_max)
                      regions[q.x() < 0 ? asis_right : asis_left].push_back(p);
                    else if (q.z() >= pubic_above_min_mm && q.z() <= pubic_above_max_mm &&
                             side <= pubic_lateral_max)
                      regions[q.x() < 0 ? pubic_right : pubic_left].push_back(p);
                  });
  return regions;
}

const char* region_name(int r) {
  static const char* names[] = {"right ASIS", "left ASIS", "right pubic", "left pubic"};
  return names[r];
}

}  // namespace

PelvicLandmarkSearch find_pelvic_landmarks(const HuVolume& ct, const PelvicLandmarkOptions& options) {
  PelvicLandmarkSearch out;
  const VolumeGeometry& g = ct.geometry;
  if (g.dims[0] < 3 || g.dims[1] < 3 || g.dims[2] < 3 ||
      ct.data.size() != static_cast<std::size_t>(g.voxel_count())) {
    out.reason = "the volume is too small to hold a pelvis";
    return out;
  }
  const double width = lps_width_mm(g);
  if (width < options.limits.inter_asis_min_mm) {
    out.reason = fmt::format(
        "the field of view is {:.0f} mm wide across the patient: both anterior superior iliac "
        "spines (an adult's lie {:.0f}-{:.0f} mm apart) cannot be in it",
        width, options.limits.inter_asis_min_mm, options.limits.inter_asis_max_mm);
    return out;
  }

  Context ctx;
  ctx.ct = &ct;
  ctx.threads = sweep::resolve_threads(options.threads);
  ctx.threshold_hu = options.bone_threshold_hu;
  ctx.spacing = g.spacing_mm;
  const BoneComponents bone = label_bone(ctx);
  std::vector<std::uint8_t> skeletal(bone.labels.count, 0);
  for (std::size_t c = 0; c < skeletal.size(); ++c)
    skeletal[c] = static_cast<double>(bone.stats[c].voxels) * g.spacing_mm.prod() >= min_component_mm3;

  const std::vector<SphereVotePeak> peaks =
      sphere_vote_peaks(ctx, paint_components(bone, skeletal, ctx.threads));
  const FemoralHeadPair heads = pick_femoral_head_pair(ct, options.bone_threshold_hu, peaks);
  if (!heads.found) {
    out.reason = heads.why;
    return out;
  }
  out.head_right_mm = heads.right_mm;
  out.head_left_mm = heads.left_mm;
  spdlog::debug("pelvic landmarks: femoral heads at {} (right) and {} (left) LPS mm",
                mm(heads.right_mm), mm(heads.left_mm));

  const HipPairFrame frame = pair_frame(heads);
  const std::vector<std::uint8_t> pelvic = pelvic_components(bone, g, skeletal, frame, heads);
  const RegionPoints regions = region_points(bone, g, pelvic, frame);
  for (int r = 0; r < 4; ++r)
    if (regions[static_cast<std::size_t>(r)].empty()) {
      out.reason = fmt::format("no pelvic bone lies where the {} landmark should be (the field of "
                               "view may cut it off)",
                               region_name(r));
      return out;
    }

  const TangentPlane plane =
      anterior_tangent_plane(ct, options.bone_threshold_hu, regions, Eigen::Vector3d(0, -1, 0));
  out.iterations = plane.iterations;
  if (!plane.converged) {
    out.reason = fmt::format("the tangent plane did not settle in {} iterations", plane.iterations);
    return out;
  }
  // A contact on the volume's face may be where the field of view cuts the bone off.
  for (int r = 0; r < 4; ++r) {
    const Eigen::Vector3d ijk = g.to_index(plane.contact_mm[static_cast<std::size_t>(r)]);
    for (int a = 0; a < 3; ++a)
      if (ijk[a] < 1.0 || ijk[a] > static_cast<double>(g.dims[static_cast<std::size_t>(a)]) - 2.0) {
        out.reason = fmt::format("the {} landmark found lies on the edge of the field of view, "
                                 "which may cut it off",
                                 region_name(r));
        return out;
      }
  }
  PelvicLandmarks found;
  found.asis_right_mm = plane.contact_mm[asis_right];
  found.asis_left_mm = plane.contact_mm[asis_left];
  found.pubic_right_mm = plane.contact_mm[pubic_right];
  found.pubic_left_mm = plane.contact_mm[pubic_left];
  spdlog::debug("pelvic landmarks: ASIS {} / {}, pubic {} / {} (right / left, LPS mm), {} "
                "iterations",
                mm(found.asis_right_mm), mm(found.asis_left_mm), mm(found.pubic_right_mm),
                mm(found.pubic_left_mm), plane.iterations);
  if (auto why = implausible_pelvic_landmarks(found, options.limits)) {
    out.reason = *why;
    return out;
  }
  out.landmarks = found;
  return out;
}

}  // namespace coxa
