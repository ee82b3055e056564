// fragment_clearance_deg (fragment_clearance.hpp): the nearest fragment bin of each area cell,
// row by row outward from the cell's own theta.
#include "osteotomy/fragment_clearance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "coxa/units.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa::detail {

namespace {

// Why 0.05 degrees: the lookup's fast atan2 is within 1e-5 rad (6e-4 degrees) and the float
// clearance within 1e-7 relative; 0.05 degrees covers both many times over.
constexpr double kLookupMarginDeg = 0.05;

}  // namespace

std::vector<float> fragment_clearance_deg(const std::vector<float>& fragment, std::int64_t n_theta,
                                          std::int64_t n_phi, double bin_rad, const CoverageGrid& grid) {
  // Per row, the phi indices of the bins that hold a depth, ascending.
  std::vector<std::vector<std::int64_t>> held(static_cast<std::size_t>(n_theta));
  for (std::int64_t it = 0; it < n_theta; ++it)
    for (std::int64_t ip = 0; ip < n_phi; ++ip)
      if (fragment[static_cast<std::size_t>(it * n_phi + ip)] >= 0.0f) held[static_cast<std::size_t>(it)].push_back(ip);

  const double slop_deg = rad_to_deg(0.5 * std::numbers::sqrt2 * bin_rad) + kLookupMarginDeg;
  std::vector<float> clearance(grid.size());
  // Each cell's search is independent: blocks of cells over every core (the sweep's setup waits
  // on this), the same clearances on any number of threads.
  constexpr std::size_t kBlock = 256;
  sweep::parallel_for((grid.size() + kBlock - 1) / kBlock, 0, [&](std::size_t block) {
    for (std::size_t e = block * kBlock; e < std::min(grid.size(), (block + 1) * kBlock); ++e) {
      const Vec3 d = grid.dir(e);
      const double theta = std::acos(std::clamp(d.z, -1.0, 1.0));
      double phi = std::atan2(d.y, d.x);
      if (phi < 0) phi += 2.0 * std::numbers::pi;
      const auto nearest_row = static_cast<std::int64_t>(std::lround(theta / bin_rad));
      // The first phi index at or above the cell's phi: on any row, the nearest held bin is the
      // held bin just below it or the one at or above it (circularly).
      const auto phi_index = static_cast<std::int64_t>(std::ceil(phi / bin_rad));
      double best = std::numbers::pi;  // the angle to the nearest held bin centre so far
      // Rows outward from the cell's theta: no bin of a row lies nearer than the row's theta
      // difference, so each side ends once that exceeds the best angle found.
      for (std::int64_t step = 0;; ++step) {
        const std::int64_t below = nearest_row - step, above = nearest_row + step;
        const bool below_open = below >= 0 && theta - static_cast<double>(below) * bin_rad <= best;
        const bool above_open = above < n_theta && static_cast<double>(above) * bin_rad - theta <= best;
        if (!below_open && !above_open) break;
        for (int side = 0; side < (step == 0 ? 1 : 2); ++side) {  // the cell's own row once
          if (side == 0 ? !below_open : !above_open) continue;
          const std::int64_t it = side == 0 ? below : above;
          const std::vector<std::int64_t>& row = held[static_cast<std::size_t>(it)];
          if (row.empty()) continue;
          const double row_theta = static_cast<double>(it) * bin_rad;
          const auto upper = std::lower_bound(row.begin(), row.end(), phi_index);
          const std::int64_t after = upper == row.end() ? row.front() : *upper;
          const std::int64_t before = upper == row.begin() ? row.back() : *(upper - 1);
          const double st = std::sin(row_theta), ct = std::cos(row_theta);
          for (const std::int64_t k : {before, after}) {
            const double bp = static_cast<double>(k) * bin_rad;
            const double dot = d.x * st * std::cos(bp) + d.y * st * std::sin(bp) + d.z * ct;
            best = std::min(best, std::acos(std::clamp(dot, -1.0, 1.0)));
          }
        }
      }
      clearance[e] = static_cast<float>(std::max(0.0, rad_to_deg(best) - slop_deg));
    }
  });
  return clearance;
}

}  // namespace coxa::detail
