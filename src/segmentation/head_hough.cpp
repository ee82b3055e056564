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
//
// The votes are cast by sphere_votes.cpp, which the pelvic landmark search shares; which edges
// vote, the cells and radii, the score, the bone test, the refinement and the ranking are the
// split's.
#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "coxa/geometry.hpp"
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr double cell_mm = 2.0;        // vote cell
constexpr double radius_step_mm = 1.0;  // the radii voted for, head_radius_min_mm to _max_mm
constexpr double radius_bin_mm = 2.0;   // votes kept apart per radius bin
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

// The rays along which a voted centre is refined: about 600 directions spread evenly over the
// sphere.
const std::vector<Eigen::Vector3d>& ray_directions() {
  static const std::vector<Eigen::Vector3d> directions = fibonacci_directions(600);
  return directions;
}

}  // namespace

std::vector<SphereCandidate> find_head_candidates(const Context& ctx, const Grid& grid,
                                                  const std::vector<std::uint8_t>& filled,
                                                  int max_candidates) {
  const HuVolume& ct = *ctx.ct;
  const Frame frame = ctx.frame(grid);
  // Edge voxels: where the CT's gradient is steep, in and around the filled component: its
  // outer surface, and the walls of the joint space whether the threshold resolved it or not.
  // "Around": within 3 mm, so that a thin subchondral shell that the threshold only partly
  // keeps still shows both its faces.
  std::vector<std::uint8_t> not_bone(filled.size());
  for (std::size_t v = 0; v < filled.size(); ++v) not_bone[v] = filled[v] ? 0 : 1;
  const std::vector<float> to_bone_mm2 =
      squared_distance_to_background(not_bone, grid, ctx.spacing, ctx.threads);
  std::vector<std::uint8_t> near_bone(filled.size());
  for (std::size_t v = 0; v < filled.size(); ++v) near_bone[v] = to_bone_mm2[v] <= 9.0f;
  std::vector<Eigen::Vector3d> points, normals;  // LPS mm, unit gradient toward brighter
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for_each_edge_point(ct, grid, near_bone,
                      {GradientStencil::central_difference, edge_gradient_min_hu_per_mm, false},
                      [&](const Eigen::Vector3d& p, const Eigen::Vector3d& u) {
                        points.push_back(p);
                        normals.push_back(u);
                        lo = lo.cwiseMin(p);
                        hi = hi.cwiseMax(p);
                      });
  if (points.size() < 100) return {};

  // Votes per centre cell and radius bin (2 mm): a sphere puts its votes at one radius, a
  // cylinder (the shaft) or an irregular bone (the trochanter) spreads them over many. The
  // cells cover the edge points and one cell more on every side.
  SphereVotes votes(VoteGrid::covering(lo, hi, cell_mm, 1),
                    {head_radius_min_mm, head_radius_max_mm, radius_step_mm, radius_bin_mm});
  for (std::size_t e = 0; e < points.size(); ++e) votes.cast(points[e], normals[e]);
  // A centre between cells still scores its full vote.
  const Index3& n = votes.grid.cells.n;
  const std::size_t cells = votes.grid.cells.count();
  const int bins = static_cast<int>(votes.convex.size());
  for (int bin = 0; bin < bins; ++bin) {
    auto& convex = votes.convex[static_cast<std::size_t>(bin)];
    auto& concave = votes.concave[static_cast<std::size_t>(bin)];
    convex = box_sum_3x3x3(convex, n);
    concave = box_sum_3x3x3(concave, n);
  }
  // The head's surface (convex, radius r) against the concave edges about it: the inner face
  // of its subchondral shell just inside r, the socket's surface a joint space beyond it.
  std::vector<float> score(cells, 0.0f);
  for (int bin = 0; bin < bins; ++bin) {
    const auto& conv = votes.convex[static_cast<std::size_t>(bin)];
    for (std::size_t c = 0; c < cells; ++c) {
      float conc = 0;
      for (int near = std::max(0, bin - 1); near <= std::min(bins - 1, bin + 2); ++near)
        conc += votes.concave[static_cast<std::size_t>(near)][c];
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
  // Every cell of a plateau counts: the sort below and the separation of the refined
  // candidates decide between them.
  for (const Index3& cell : local_maxima(score, n, std::numeric_limits<float>::denorm_min(),
                                         PlateauRule::every_cell)) {
    const Eigen::Vector3d centre = votes.grid.centre_of(cell);
    if (inside_bone(centre))
      peaks.push_back({score[votes.grid.cells.index(cell[0], cell[1], cell[2])], centre});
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
        drops.push_back(trilinear_hu(ct, c + (rr - ray_half_base_mm) * d) -
                        trilinear_hu(ct, c + (rr + ray_half_base_mm) * d));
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
