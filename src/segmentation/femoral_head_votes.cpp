// Femoral heads by sphere votes (a Hough transform for spheres of femoral-head size): the
// anchors of the pelvic landmark search. Each bone boundary voxel votes for the points at
// 18-30 mm from it along its HU gradient (into the bone: the centre of a convex head) and
// against it (out of the bone: the centre of a concave socket). A femoral head and its
// acetabulum are concentric spheres, so both vote for one point; the shafts, the vertebral
// bodies and the pelvic ring are cylinders or flat, and spread their votes along lines and
// sheets. No hole filling is needed: a head whose trabecular interior falls below the bone
// threshold still has its cortex and the socket around it. The votes are cast by
// sphere_votes.cpp, which the pelvis/femur split shares; which edges vote, the cells and radii
// and the tests of the peaks are this search's.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "coxa/units.hpp"
#include "segmentation/pelvic_landmarks_detail.hpp"

namespace coxa::seg {

namespace {

constexpr double bin_mm = 3.0;
constexpr double radius_min_mm = 18.0, radius_max_mm = 30.0, radius_step_mm = 2.0;
constexpr double min_gradient_hu_per_mm = 20.0;  // flatter: noise, no edge direction
constexpr std::size_t max_peaks = 40;
constexpr double peak_floor = 0.05;       // of the strongest peak
constexpr double peak_separation_mm = 15;  // one object's votes straddle several bins

// The acetabular roof test: bone 32-50 mm from the centre in the cone within 45 deg of
// superior (a head's own bone ends before 32 mm; the roof over it is over 10 mm thick). A
// greater trochanter, the other sphere-like bone near the hip, has muscle above it.
constexpr double roof_from_mm = 32, roof_to_mm = 50, roof_cone_deg = 45;
constexpr int roof_directions = 400;  // on the whole sphere; about 60 fall in the cone

// A femoral head is a ball of dense cancellous bone: most of the ball of 15 mm about its centre
// is at or above the bone threshold. Peaks amid the iliac wing, in the spinal canal or in a
// vertebral body's sparser bone have far less.
constexpr double inner_radius_mm = 15, inner_step_mm = 1.5;

// The acetabular roof test's directions: the whole sphere's, those in the cone taken.
const std::vector<Eigen::Vector3d>& roof_test_directions() {
  static const std::vector<Eigen::Vector3d> directions = fibonacci_directions(roof_directions);
  return directions;
}

}  // namespace

std::vector<SphereVotePeak> sphere_vote_peaks(const Context& ctx,
                                              const std::vector<std::uint8_t>& mask) {
  const HuVolume& ct = *ctx.ct;
  const VolumeGeometry& g = ct.geometry;
  // The cells cover the volume's LPS bounding box (its corner voxels' centres).
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d ijk((c & 1) ? static_cast<double>(g.dims[0] - 1) : 0.0,
                              (c & 2) ? static_cast<double>(g.dims[1] - 1) : 0.0,
                              (c & 4) ? static_cast<double>(g.dims[2] - 1) : 0.0);
    const Eigen::Vector3d p = g.to_lps(ijk);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // All radii in one bin: a head's size need not be told here.
  SphereVotes by_curvature(VoteGrid::covering(lo, hi, bin_mm, 0),
                           {radius_min_mm, radius_max_mm, radius_step_mm});
  for_each_edge_point(ct, Grid{{0, 0, 0}, g.dims}, mask,
                      {GradientStencil::sobel, min_gradient_hu_per_mm, true},
                      [&](const Eigen::Vector3d& p, const Eigen::Vector3d& into_bone) {
                        by_curvature.cast(p, into_bone);
                      });
  // One head and its socket: the convex and the concave votes count together (vote counts,
  // exact in float, so the order of the sums does not matter).
  const VoteGrid& grid = by_curvature.grid;
  std::vector<float> votes = std::move(by_curvature.convex[0]);
  for (std::size_t v = 0; v < votes.size(); ++v) votes[v] += by_curvature.concave[0][v];
  // A centre's votes straddle bins.
  const std::vector<float> smooth = box_sum_3x3x3(votes, grid.cells.n);

  const float top = *std::max_element(smooth.begin(), smooth.end());
  std::vector<SphereVotePeak> peaks;
  if (!(top > 0)) return peaks;
  // Ties go to the lower index, so a plateau gives one peak.
  for (const Index3& peak : local_maxima(smooth, grid.cells.n, peak_floor * top,
                                         PlateauRule::lowest_index)) {
    // The centre: the raw votes' mean position over the peak's 3 x 3 x 3 cells.
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double weight = 0;
    for (int dc = -1; dc <= 1; ++dc)
      for (int db = -1; db <= 1; ++db)
        for (int da = -1; da <= 1; ++da) {
          const Index3 cell{peak[0] + da, peak[1] + db, peak[2] + dc};
          const double raw = votes[grid.cells.index(cell[0], cell[1], cell[2])];
          weighted += raw * grid.centre_of(cell);
          weight += raw;
        }
    if (!(weight > 0)) continue;
    const float here = smooth[grid.cells.index(peak[0], peak[1], peak[2])];
    peaks.push_back({weighted / weight, static_cast<double>(here)});
  }
  std::sort(peaks.begin(), peaks.end(),
            [](const SphereVotePeak& x, const SphereVotePeak& y) { return x.votes > y.votes; });
  std::vector<SphereVotePeak> kept;
  for (const SphereVotePeak& p : peaks) {
    bool near_stronger = false;
    for (const SphereVotePeak& q : kept)
      near_stronger = near_stronger || (p.center_mm - q.center_mm).norm() < peak_separation_mm;
    if (!near_stronger) kept.push_back(p);
    if (kept.size() == max_peaks) break;
  }
  return kept;
}

double acetabular_roof_fraction(const HuVolume& ct, double threshold_hu, const Eigen::Vector3d& c) {
  const double cos_cone = std::cos(deg_to_rad(roof_cone_deg));
  int in_cone = 0, covered = 0;
  for (const Eigen::Vector3d& d : roof_test_directions()) {
    if (d.z() < cos_cone) continue;
    ++in_cone;
    bool hit = false;
    for (double r = roof_from_mm; r <= roof_to_mm && !hit; r += 1.0)
      hit = trilinear_hu(ct, c + r * d) >= threshold_hu;
    covered += hit;
  }
  return in_cone > 0 ? static_cast<double>(covered) / in_cone : 0.0;
}

double bone_fraction_within(const HuVolume& ct, double threshold_hu, const Eigen::Vector3d& c) {
  int inside = 0, bone = 0;
  const int n = static_cast<int>(inner_radius_mm / inner_step_mm);
  for (int a = -n; a <= n; ++a)
    for (int b = -n; b <= n; ++b)
      for (int e = -n; e <= n; ++e) {
        const Eigen::Vector3d d = inner_step_mm * Eigen::Vector3d(a, b, e);
        if (d.norm() > inner_radius_mm) continue;
        ++inside;
        bone += trilinear_hu(ct, c + d) >= threshold_hu;
      }
  return static_cast<double>(bone) / inside;
}

FemoralHeadPair pick_femoral_head_pair(const HuVolume& ct, double threshold_hu,
                                       const std::vector<SphereVotePeak>& peaks) {
  // Adult hip centres lie 150-215 mm apart (the greater trochanters 250-330 mm). The pelvis may
  // be turned in the scanner, but a supine patient's hips stay about level (oblique by up to
  // about 11 deg: rise / apart <= 0.2) and turned by up to about 27 deg (depth / apart <= 0.45).
  constexpr double min_apart_mm = 140, max_apart_mm = 230, max_rise = 0.2, max_depth = 0.45;
  constexpr double min_roof = 0.35;           // a normal hip covers about 0.7-0.8 of the cone
  constexpr double min_strength_ratio = 0.3;  // the weaker head against the stronger
  std::vector<double> score(peaks.size());
  for (std::size_t p = 0; p < peaks.size(); ++p) {
    const Eigen::Vector3d& c = peaks[p].center_mm;
    const double roof = acetabular_roof_fraction(ct, threshold_hu, c);
    // The bone share inside falls as the threshold rises, for heads and the rest alike: a
    // weight that ranks the peaks, not a floor.
    score[p] = roof >= min_roof ? peaks[p].votes * roof * bone_fraction_within(ct, threshold_hu, c) : 0.0;
  }
  FemoralHeadPair best;
  double best_score = 0;
  for (std::size_t a = 0; a < peaks.size(); ++a)
    for (std::size_t b = a + 1; b < peaks.size(); ++b) {
      const Eigen::Vector3d d = peaks[b].center_mm - peaks[a].center_mm;
      const double apart = d.norm();
      if (apart < min_apart_mm || apart > max_apart_mm) continue;
      if (std::abs(d.z()) > max_rise * apart || std::abs(d.y()) > max_depth * apart) continue;
      const double weak = std::min(score[a], score[b]);
      if (!(weak > 0) || weak < min_strength_ratio * std::max(score[a], score[b])) continue;
      if (weak <= best_score) continue;
      best_score = weak;
      best.found = true;
      const bool a_right = peaks[a].center_mm.x() < peaks[b].center_mm.x();  // LPS: right is -x
      best.right_mm = a_right ? peaks[a].center_mm : peaks[b].center_mm;
      best.left_mm = a_right ? peaks[b].center_mm : peaks[a].center_mm;
    }
  if (!best.found)
    best.why = peaks.empty()
                   ? std::string("no femoral head was found")
                   : fmt::format("no two femoral heads in their sockets {:.0f}-{:.0f} mm apart "
                                 "across the body were found (a field of view with one hip?)",
                                 min_apart_mm, max_apart_mm);
  return best;
}

}  // namespace coxa::seg
