// Spring-length percentiles and the stiffness floor's share (spring_lengths.hpp).
#include "coxa/spring_lengths.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

namespace coxa {

double weighted_percentile(const std::vector<double>& values, const std::vector<double>& weights,
                           double p) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  const double total = std::accumulate(weights.begin(), weights.end(), 0.0);
  double below = 0;
  for (std::size_t i : order) {
    below += weights[i];
    if (below >= 0.01 * p * total) return values[i];
  }
  return values.empty() ? 0.0 : values[order.back()];
}

SpringLengthSummary summarize_spring_lengths(const JointSurface& s, double floor_mm) {
  SpringLengthSummary r;
  r.floor_mm = floor_mm;
  if (s.thickness_mm.empty() || s.size() == 0) return r;
  for (std::size_t i = 0; i < spring_length_percentiles.size(); ++i)
    r.percentile_mm[i] = weighted_percentile(s.thickness_mm, s.area_mm2, spring_length_percentiles[i]);
  double floor_area = 0, total = 0;
  for (std::size_t t = 0; t < s.size(); ++t) {
    total += s.area_mm2[t];
    if (s.thickness_mm[t] < floor_mm) {
      ++r.springs_on_floor;
      floor_area += s.area_mm2[t];
    }
  }
  r.area_on_floor_pct = total > 0 ? 100.0 * floor_area / total : 0.0;
  if (r.area_on_floor_pct > floor_area_warning_pct)
    r.warning = fmt::format(
        "{:.1f} % of the joint surface ({} springs) has a spring length under the floor "
        "material.min_thickness_mm = {:g} mm and is computed with the floor instead: thin or "
        "missing cartilage, or surfaces that overlap (for cartilage-layer meshes pass "
        "--mesh-kind cartilage; check the segmentation)",
        r.area_on_floor_pct, r.springs_on_floor, floor_mm);
  return r;
}

}  // namespace coxa
