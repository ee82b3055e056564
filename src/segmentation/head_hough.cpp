// Where is the femoral head in a bone component that holds pelvis and femur joined across the
// joint space? A Hough transform for spheres on the CT's bone edges (Ballard's generalisation
// of the circle transform): every edge voxel in and around the component votes, for each radius of the
// adult femoral head range, for the centre its gradient points at. A sphere's edge voxels all
// vote for its centre; anything else spreads its votes.
//
// The joint is told from other round things by having both curvatures around one centre:
// convex edges (bright inside: the head's surface) and concave edges (bright outside: the
// socket's surface and the inner face of the head's subchondral shell). A contrast-filled
// bladder or a vessel is only convex; a cylinder (the femoral shaft) smears its votes along a
// line. The score is the geometric mean of the two accumulators, and a centre must lie inside
// the component's bone (with its marrow filled): a femoral head centre is in bone.
#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "coxa/geometry.hpp"
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr double cell_mm = 2.0;       // accumulator cell
constexpr double radius_bin_mm = 2.0;  // accumulator radius bin
constexpr double min_separation_mm = 10.0;  // distinct candidates lie at least this far apart
constexpr std::size_t peaks_refined = 40;   // Hough peaks refined and ranked by sphericity
// A bone edge: cortex (several hundred HU above soft tissue) reached within a few millimetres;
// trabecular texture and noise stay below it mostly, and what passes spreads its votes.
constexpr double edge_gradient_min_hu_per_mm = 60.0;
// The head's surface along a ray: a fall of at least this going outward.
constexpr double edge_drop_min_hu = 50.0;  // over 1 mm
constexpr double ray_from_mm = head_radius_min_mm - 2, ray_to_mm = head_radius_max_mm + 4,
                 ray_step_mm = 0.25;
// The fall is measured over +-0.5 mm: a wider base straddles a joint space of 1.5 mm and
// cancels the head's own edge against the socket's.
constexpr double ray_half_base_mm = 0.5;

// HU gradient (HU/mm, LPS) at CT voxel (i, j, k) by central differences, clamped at the border.
Eigen::Vector3d gradient_lps(const HuVolume& ct, std::int64_t i, std::int64_t j, std::int64_t k) {
  const VolumeGeometry& g = ct.geometry;
  const std::int64_t at[3] = {i, j, k};
  Eigen::Vector3d d_index;
  for (int a = 0; a < 3; ++a) {
    std::int64_t lo[3] = {i, j, k}, hi[3] = {i, j, k};
    lo[a] = std::max<std::int64_t>(0, at[a] - 1);
    hi[a] = std::min<std::int64_t>(g.dims[static_cast<std::size_t>(a)] - 1, at[a] + 1);
    const double span = static_cast<double>(hi[a] - lo[a]) * g.spacing_mm[a];
    d_index[a] = span > 0 ? (ct.at(hi[0], hi[1], hi[2]) - ct.at(lo[0], lo[1], lo[2])) / span : 0.0;
  }
  // d_index holds dHU/d(mm along each image axis); the axes are the direction's columns.
  return g.direction * d_index;
}

struct Accumulator {
  Eigen::Vector3d origin;  // LPS of cell (0, 0, 0)'s corner
  Index3 n{0, 0, 0};
  std::size_t index(std::int64_t a, std::int64_t b, std::int64_t c) const {
    return static_cast<std::size_t>(a + n[0] * (b + n[1] * c));
  }
  void vote(std::vector<float>& acc, const Eigen::Vector3d& p) {
    const Eigen::Vector3d x = (p - origin) / cell_mm;
    const auto a = static_cast<std::int64_t>(std::floor(x.x())),
               b = static_cast<std::int64_t>(std::floor(x.y())),
               c = static_cast<std::int64_t>(std::floor(x.z()));
    if (a < 0 || b < 0 || c < 0 || a >= n[0] || b >= n[1] || c >= n[2]) return;
    acc[index(a, b, c)] += 1.0f;
  }
  Eigen::Vector3d centre_of(std::int64_t a, std::int64_t b, std::int64_t c) const {
    return origin + cell_mm * Eigen::Vector3d(a + 0.5, b + 0.5, c + 0.5);
  }
};

// 3 x 3 x 3 box sum: a centre between cells still scores its full vote.
std::vector<float> box_sum(const std::vector<float>& in, const Index3& n) {
  std::vector<float> a(in.size()), b(in.size());
  const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
  const std::vector<float>* src = &in;
  std::vector<float>* dst = &a;
  for (int axis = 0; axis < 3; ++axis) {
    for (std::int64_t c = 0; c < n[2]; ++c)
      for (std::int64_t bb = 0; bb < n[1]; ++bb)
        for (std::int64_t aa = 0; aa < n[0]; ++aa) {
          const std::int64_t at[3] = {aa, bb, c};
          const std::int64_t v = aa + n[0] * (bb + n[1] * c);
          float s = (*src)[static_cast<std::size_t>(v)];
          if (at[axis] > 0) s += (*src)[static_cast<std::size_t>(v - stride[axis])];
          if (at[axis] + 1 < n[axis]) s += (*src)[static_cast<std::size_t>(v + stride[axis])];
          (*dst)[static_cast<std::size_t>(v)] = s;
        }
    src = dst;
    dst = dst == &a ? &b : &a;
  }
  return *src;
}

// About 600 directions spread evenly over the sphere (a Fibonacci lattice).
const std::vector<Eigen::Vector3d>& ray_directions() {
  static const std::vector<Eigen::Vector3d> dirs = [] {
    constexpr int n = 600;
    std::vector<Eigen::Vector3d> out;
    const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
      const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z);
      out.emplace_back(rho * std::cos(golden * i), rho * std::sin(golden * i), z);
    }
    return out;
  }();
  return dirs;
}

}  // namespace

std::vector<SphereCandidate> find_head_candidates(const Context& ctx, const Grid& grid,
                                                  const std::vector<std::uint8_t>& filled,
                                                  int max_candidates) {
  const HuVolume& ct = *ctx.ct;
  const Frame frame = ctx.frame(grid);
  // Edge voxels: where the CT's gradient is steep, in and around the filled component: its
  // outer surface, and the walls of the joint space whether the threshold resolved it or not.
  std::vector<Eigen::Vector3d> points, normals;  // LPS mm, unit gradient toward brighter
  // "Around": within 3 mm, so that a thin subchondral shell that the threshold only partly
  // keeps still shows both its faces.
  std::vector<std::uint8_t> not_bone(filled.size());
  for (std::size_t v = 0; v < filled.size(); ++v) not_bone[v] = filled[v] ? 0 : 1;
  const std::vector<float> to_bone_mm2 =
      squared_distance_to_background(not_bone, grid, ctx.spacing, ctx.threads);
  const auto near_bone = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return to_bone_mm2[grid.index(i, j, k)] <= 9.0f;
  };
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < grid.n[1]; ++j)
      for (std::int64_t i = 0; i < grid.n[0]; ++i) {
        if (!near_bone(i, j, k)) continue;
        const Eigen::Vector3d g =
            gradient_lps(ct, grid.lo[0] + i, grid.lo[1] + j, grid.lo[2] + k);
        const double norm = g.norm();
        if (!(norm >= edge_gradient_min_hu_per_mm)) continue;
        const Eigen::Vector3d p =
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        points.push_back(p);
        normals.push_back(g / norm);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
  if (points.size() < 100) return {};


  // Votes per centre cell and radius bin (2 mm): a sphere puts its votes at one radius, a
  // cylinder (the shaft) or an irregular bone (the trochanter) spreads them over many.
  Accumulator acc;
  acc.origin = lo.array() - cell_mm;
  for (int a = 0; a < 3; ++a)
    acc.n[a] = static_cast<std::int64_t>(std::ceil((hi[a] - lo[a]) / cell_mm)) + 3;
  const std::size_t cells = static_cast<std::size_t>(acc.n[0] * acc.n[1] * acc.n[2]);
  const int bins = static_cast<int>((head_radius_max_mm - head_radius_min_mm) / radius_bin_mm) + 1;
  std::vector<std::vector<float>> convex_by_r(static_cast<std::size_t>(bins)),
      concave_by_r(static_cast<std::size_t>(bins));
  for (int bin = 0; bin < bins; ++bin) {
    convex_by_r[static_cast<std::size_t>(bin)].assign(cells, 0.0f);
    concave_by_r[static_cast<std::size_t>(bin)].assign(cells, 0.0f);
  }
  for (std::size_t e = 0; e < points.size(); ++e)
    for (double r = head_radius_min_mm; r <= head_radius_max_mm; r += 1.0) {
      const auto bin = static_cast<std::size_t>((r - head_radius_min_mm) / radius_bin_mm);
      acc.vote(convex_by_r[bin], points[e] + r * normals[e]);
      acc.vote(concave_by_r[bin], points[e] - r * normals[e]);
    }
  for (int bin = 0; bin < bins; ++bin) {
    convex_by_r[static_cast<std::size_t>(bin)] = box_sum(convex_by_r[static_cast<std::size_t>(bin)], acc.n);
    concave_by_r[static_cast<std::size_t>(bin)] = box_sum(concave_by_r[static_cast<std::size_t>(bin)], acc.n);
  }
  // The head's surface (convex, radius r) against the concave edges about it: the inner face
  // of its subchondral shell just inside r, the socket's surface a joint space beyond it.
  std::vector<float> score(cells, 0.0f);
  for (int bin = 0; bin < bins; ++bin) {
    const auto& conv = convex_by_r[static_cast<std::size_t>(bin)];
    for (std::size_t c = 0; c < cells; ++c) {
      float conc = 0;
      for (int near = std::max(0, bin - 1); near <= std::min(bins - 1, bin + 2); ++near)
        conc += concave_by_r[static_cast<std::size_t>(near)][c];
      score[c] = std::max(score[c], std::sqrt(conv[c] * conc));
    }
  }

  // Local maxima whose centre lies in bone, best first. An osteopenic head's trabecular bone
  // falls below the threshold in places (voids open to the joint space, not filled as
  // cavities), so "in bone" is a quarter of the ball of 8 mm about the centre, not the centre
  // voxel itself; a contrast-filled bladder or a vessel has no bone about its centre.
  const auto inside_bone = [&](const Eigen::Vector3d& p) {
    constexpr double ball_mm = 8.0;
    std::int64_t total = 0, bone = 0;
    const Eigen::Vector3d x = ct.geometry.to_index(p);
    Index3 lo_i{}, hi_i{};
    for (int a = 0; a < 3; ++a) {
      const double reach = ball_mm / ctx.spacing[a];
      lo_i[a] = static_cast<std::int64_t>(std::floor(x[a] - reach)) - grid.lo[a];
      hi_i[a] = static_cast<std::int64_t>(std::ceil(x[a] + reach)) - grid.lo[a];
    }
    for (std::int64_t k = lo_i[2]; k <= hi_i[2]; ++k)
      for (std::int64_t j = lo_i[1]; j <= hi_i[1]; ++j)
        for (std::int64_t i = lo_i[0]; i <= hi_i[0]; ++i) {
          const Eigen::Vector3d q =
              frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
          if ((q - p).squaredNorm() > ball_mm * ball_mm) continue;
          ++total;
          if (i >= 0 && j >= 0 && k >= 0 && i < grid.n[0] && j < grid.n[1] && k < grid.n[2])
            bone += filled[grid.index(i, j, k)] != 0;
        }
    return total > 0 && 4 * bone >= total;
  };
  struct Peak {
    float score;
    Eigen::Vector3d centre;
  };
  std::vector<Peak> peaks;
  const auto& n = acc.n;
  for (std::int64_t c = 1; c + 1 < n[2]; ++c)
    for (std::int64_t b = 1; b + 1 < n[1]; ++b)
      for (std::int64_t a = 1; a + 1 < n[0]; ++a) {
        const float s = score[acc.index(a, b, c)];
        if (s <= 0) continue;
        bool is_max = true;
        for (int dc = -1; dc <= 1 && is_max; ++dc)
          for (int db = -1; db <= 1 && is_max; ++db)
            for (int da = -1; da <= 1; ++da)
              if ((da || db || dc) && score[acc.index(a + da, b + db, c + dc)] > s) {
                is_max = false;
                break;
              }
        if (!is_max) continue;
        const Eigen::Vector3d centre = acc.centre_of(a, b, c);
        if (inside_bone(centre)) peaks.push_back({s, centre});
      }
  std::sort(peaks.begin(), peaks.end(), [](const Peak& x, const Peak& y) {
    return x.score != y.score ? x.score > y.score
                              : std::lexicographical_compare(x.centre.data(), x.centre.data() + 3,
                                                             y.centre.data(), y.centre.data() + 3);
  });

  // The strongest peaks, refined; then ranked by how spherical the CT is about each: the share
  // of rays whose steepest outward fall lies on the refined sphere. The Hough score finds the
  // places worth looking at, but a large irregular bone (the greater trochanter, the ilium)
  // can outvote an osteopenic head whose thin shell gives few edges; few things in the pelvis
  // are as spherical as the femoral head.
  struct Refined {
    SphereCandidate sphere;
    std::size_t on_sphere = 0;
  };
  std::vector<Refined> refined;
  std::vector<Eigen::Vector3d> tried;
  for (const Peak& peak : peaks) {
    if (tried.size() >= peaks_refined) break;
    bool distinct = true;
    for (const auto& t : tried) distinct = distinct && (t - peak.centre).norm() >= min_separation_mm;
    if (!distinct) continue;
    tried.push_back(peak.centre);
    // Along rays from the voted centre, where the HU falls steeply going outward is the head's
    // surface (its subchondral bone against the joint space or soft tissue); a
    // geometric least-squares sphere through the points near the rays' median distance, then
    // twice through the points near the fitted sphere (the roof where a thick slice fuses head
    // and acetabulum, the neck and the fovea fall steeply elsewhere and drop out).
    Eigen::Vector3d c = peak.centre;
    std::vector<Eigen::Vector3d> surface;
    std::vector<double> dist;
    std::vector<double> drops;
    for (const Eigen::Vector3d& d : ray_directions()) {
      drops.clear();
      double max_drop = 0;
      for (double rr = ray_from_mm; rr <= ray_to_mm; rr += ray_step_mm) {
        drops.push_back(sample_hu(ct, c + (rr - ray_half_base_mm) * d) -
                        sample_hu(ct, c + (rr + ray_half_base_mm) * d));
        max_drop = std::max(max_drop, drops.back());
      }
      if (max_drop < edge_drop_min_hu) continue;
      // The innermost fall at least half as steep as the steepest: the head's own surface
      // rather than the back face of a dense acetabular plate beyond a narrow joint space.
      for (std::size_t s = 1; s + 1 < drops.size(); ++s)
        if (drops[s] >= 0.5 * max_drop && drops[s] >= drops[s - 1] && drops[s] >= drops[s + 1]) {
          const double best_r = ray_from_mm + ray_step_mm * static_cast<double>(s);
          surface.push_back(c + best_r * d);
          dist.push_back(best_r);
          break;
        }
    }
    if (surface.size() < 50) continue;
    std::nth_element(dist.begin(), dist.begin() + static_cast<std::ptrdiff_t>(dist.size() / 2), dist.end());
    double r = dist[dist.size() / 2];
    bool fitted = false;
    for (double tol : {3.0, 1.5, 1.0}) {
      std::vector<Eigen::Vector3d> near;
      for (const auto& p : surface)
        if (std::abs((p - c).norm() - r) <= tol) near.push_back(p);
      if (near.size() < 50) break;
      const SphereFit fit = fit_sphere(near);
      if (!std::isfinite(fit.radius_mm)) break;
      c = fit.center_mm;
      r = fit.radius_mm;
      fitted = true;
    }
    if (!fitted || !(r >= head_radius_min_mm - 2 && r <= head_radius_max_mm + 2)) continue;
    std::size_t on_sphere = 0;
    for (const auto& p : surface) on_sphere += std::abs((p - c).norm() - r) <= 1.5;
    spdlog::debug("segmentation: head candidate voted at ({:.1f}, {:.1f}, {:.1f}), refined to "
                  "({:.1f}, {:.1f}, {:.1f}) r {:.1f} mm, {} of {} rays on it, score {:.0f}",
                  peak.centre.x(), peak.centre.y(), peak.centre.z(), c.x(), c.y(), c.z(), r,
                  on_sphere, ray_directions().size(), peak.score);
    refined.push_back({{c, r, peak.score}, on_sphere});
  }
  std::stable_sort(refined.begin(), refined.end(), [](const Refined& x, const Refined& y) {
    return x.on_sphere > y.on_sphere;
  });
  std::vector<SphereCandidate> out;
  for (const Refined& x : refined) {
    if (static_cast<int>(out.size()) >= max_candidates) break;
    bool distinct = true;
    for (const auto& o : out) distinct = distinct && (o.center - x.sphere.center).norm() >= min_separation_mm;
    if (distinct) out.push_back(x.sphere);
  }
  return out;
}

}  // namespace coxa::seg
