// Femoral heads by sphere votes (a Hough transform for spheres of femoral-head size): the
// anchors of the pelvic landmark search. Each bone boundary voxel votes for the points at
// 18-30 mm from it along its HU gradient (into the bone: the centre of a convex head) and
// against it (out of the bone: the centre of a concave socket). A femoral head and its
// acetabulum are concentric spheres, so both vote for one point; the shafts, the vertebral
// bodies and the pelvic ring are cylinders or flat, and spread their votes along lines and
// sheets. No hole filling is needed: a head whose trabecular interior falls below the bone
// threshold still has its cortex and the socket around it.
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

// Votes on a grid of bins aligned with LPS, covering the volume's LPS bounding box.
struct Accumulator {
  Eigen::Vector3d lo{0, 0, 0};
  std::array<std::int64_t, 3> n{0, 0, 0};
  std::vector<float> votes;

  std::int64_t index(std::int64_t a, std::int64_t b, std::int64_t c) const {
    return a + n[0] * (b + n[1] * c);
  }
  void add(const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - lo) / bin_mm;
    const auto a = static_cast<std::int64_t>(std::floor(q.x()));
    const auto b = static_cast<std::int64_t>(std::floor(q.y()));
    const auto c = static_cast<std::int64_t>(std::floor(q.z()));
    if (a < 0 || b < 0 || c < 0 || a >= n[0] || b >= n[1] || c >= n[2]) return;
    votes[static_cast<std::size_t>(index(a, b, c))] += 1.0f;
  }
  Eigen::Vector3d centre(double a, double b, double c) const {
    return lo + bin_mm * Eigen::Vector3d(a + 0.5, b + 0.5, c + 0.5);
  }
};

Accumulator make_accumulator(const VolumeGeometry& g) {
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
  Accumulator acc;
  acc.lo = lo;
  for (int a = 0; a < 3; ++a)
    acc.n[static_cast<std::size_t>(a)] =
        std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil((hi[a] - lo[a]) / bin_mm)) + 1);
  acc.votes.assign(static_cast<std::size_t>(acc.n[0] * acc.n[1] * acc.n[2]), 0.0f);
  return acc;
}

// 3 x 3 x 3 box sum: a centre's votes straddle bins.
std::vector<float> box_sum(const Accumulator& acc) {
  std::vector<float> out(acc.votes.size(), 0.0f), tmp(acc.votes.size(), 0.0f);
  const std::vector<float>* src = &acc.votes;
  std::vector<float>* dst = &tmp;
  const std::array<std::int64_t, 3> stride{1, acc.n[0], acc.n[0] * acc.n[1]};
  for (int axis = 0; axis < 3; ++axis) {
    const std::int64_t len = acc.n[static_cast<std::size_t>(axis)];
    const std::int64_t s = stride[static_cast<std::size_t>(axis)];
    for (std::size_t v = 0; v < src->size(); ++v) {
      const std::int64_t pos = (static_cast<std::int64_t>(v) / s) % len;
      float sum = (*src)[v];
      if (pos > 0) sum += (*src)[v - static_cast<std::size_t>(s)];
      if (pos + 1 < len) sum += (*src)[v + static_cast<std::size_t>(s)];
      (*dst)[v] = sum;
    }
    src = dst;
    dst = dst == &tmp ? &out : &tmp;
  }
  return *src;
}

}  // namespace

std::vector<SphereVotePeak> sphere_vote_peaks(const Context& ctx,
                                              const std::vector<std::uint8_t>& mask) {
  const HuVolume& ct = *ctx.ct;
  const VolumeGeometry& g = ct.geometry;
  const Grid grid{{0, 0, 0}, g.dims};
  Accumulator acc = make_accumulator(g);
  const Eigen::Vector3d s = g.spacing_mm;
  const std::array<std::int64_t, 3> stride{1, g.dims[0], g.dims[0] * g.dims[1]};
  std::vector<double> radii;
  for (double r = radius_min_mm; r <= radius_max_mm + 1e-9; r += radius_step_mm) radii.push_back(r);

  for (std::int64_t k = 1; k + 1 < g.dims[2]; ++k)
    for (std::int64_t j = 1; j + 1 < g.dims[1]; ++j)
      for (std::int64_t i = 1; i + 1 < g.dims[0]; ++i) {
        const auto v = static_cast<std::int64_t>(grid.index(i, j, k));
        if (!mask[static_cast<std::size_t>(v)]) continue;
        bool boundary = false;
        for (int a = 0; a < 3 && !boundary; ++a) {
          const std::int64_t st = stride[static_cast<std::size_t>(a)];
          boundary = !mask[static_cast<std::size_t>(v - st)] || !mask[static_cast<std::size_t>(v + st)];
        }
        if (!boundary) continue;
        // Sobel: the difference across the voxel, averaged over the 3 x 3 neighbours around
        // that axis (weights 1 2 1), so noise and the slices' steps turn the direction less.
        Eigen::Vector3d grad_index = Eigen::Vector3d::Zero();  // HU per mm along the index axes
        for (int a = 0; a < 3; ++a) {
          const int b = (a + 1) % 3, c = (a + 2) % 3;
          const std::int64_t sa = stride[static_cast<std::size_t>(a)];
          const std::int64_t sb = stride[static_cast<std::size_t>(b)], sc = stride[static_cast<std::size_t>(c)];
          double diff = 0;
          for (int db = -1; db <= 1; ++db)
            for (int dc = -1; dc <= 1; ++dc) {
              const double w = (db == 0 ? 2.0 : 1.0) * (dc == 0 ? 2.0 : 1.0);
              const std::int64_t o = v + db * sb + dc * sc;
              diff += w * (static_cast<double>(ct.data[static_cast<std::size_t>(o + sa)]) -
                           static_cast<double>(ct.data[static_cast<std::size_t>(o - sa)]));
            }
          grad_index[a] = diff / (16.0 * 2.0 * s[a]);
        }
        const Eigen::Vector3d grad = g.direction * grad_index;  // into the bone
        const double norm = grad.norm();
        if (!(norm >= min_gradient_hu_per_mm)) continue;
        const Eigen::Vector3d u = grad / norm;
        const Eigen::Vector3d p = g.to_lps(Eigen::Vector3d(static_cast<double>(i),
                                                           static_cast<double>(j),
                                                           static_cast<double>(k)));
        for (double r : radii) {
          acc.add(p + r * u);
          acc.add(p - r * u);
        }
      }

  const std::vector<float> smooth = box_sum(acc);
  const float top = *std::max_element(smooth.begin(), smooth.end());
  std::vector<SphereVotePeak> peaks;
  if (!(top > 0)) return peaks;
  for (std::int64_t c = 1; c + 1 < acc.n[2]; ++c)
    for (std::int64_t b = 1; b + 1 < acc.n[1]; ++b)
      for (std::int64_t a = 1; a + 1 < acc.n[0]; ++a) {
        const std::int64_t v = acc.index(a, b, c);
        const float here = smooth[static_cast<std::size_t>(v)];
        if (here < peak_floor * top) continue;
        bool is_max = true;
        Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
        double weight = 0;
        for (int dc = -1; dc <= 1 && is_max; ++dc)
          for (int db = -1; db <= 1 && is_max; ++db)
            for (int da = -1; da <= 1 && is_max; ++da) {
              const std::int64_t w = acc.index(a + da, b + db, c + dc);
              const float there = smooth[static_cast<std::size_t>(w)];
              // Ties go to the lower index, so a plateau gives one peak.
              if (there > here || (there == here && w < v)) is_max = false;
              const double raw = acc.votes[static_cast<std::size_t>(w)];
              weighted += raw * acc.centre(static_cast<double>(a + da), static_cast<double>(b + db),
                                           static_cast<double>(c + dc));
              weight += raw;
            }
        if (!is_max || !(weight > 0)) continue;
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
  for (int i = 0; i < roof_directions; ++i) {
    // Fibonacci sphere: near-uniform directions.
    const double z = 1.0 - 2.0 * (i + 0.5) / roof_directions;
    if (z < cos_cone) continue;
    const double rho = std::sqrt(1.0 - z * z), phi = 2.399963229728653 * i;
    const Eigen::Vector3d d(rho * std::cos(phi), rho * std::sin(phi), z);
    ++in_cone;
    bool hit = false;
    for (double r = roof_from_mm; r <= roof_to_mm && !hit; r += 1.0)
      hit = sample_hu(ct, c + r * d) >= threshold_hu;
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
        bone += sample_hu(ct, c + d) >= threshold_hu;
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
