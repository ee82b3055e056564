#include "report/colormap.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace coxa::report {

std::string hex(const Rgb& c) { return fmt::format("#{:02x}{:02x}{:02x}", c.r, c.g, c.b); }

Rgb viridis(double t) {
  // viridis at t = 0, 0.125, ..., 1
  static constexpr std::array<std::array<double, 3>, 9> k = {{{68, 1, 84},
                                                               {71, 44, 122},
                                                               {59, 81, 139},
                                                               {44, 113, 142},
                                                               {33, 144, 141},
                                                               {39, 173, 129},
                                                               {92, 200, 99},
                                                               {170, 220, 50},
                                                               {253, 231, 37}}};
  if (std::isnan(t)) return Rgb{160, 160, 160};
  t = std::clamp(t, 0.0, 1.0);
  const double s = t * 8.0;
  const int i = std::min(7, static_cast<int>(s));
  const double f = s - i;
  auto mix = [&](int c) {
    return static_cast<std::uint8_t>(std::lround(k[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)] * (1 - f) +
                                                 k[static_cast<std::size_t>(i + 1)][static_cast<std::size_t>(c)] * f));
  };
  return Rgb{mix(0), mix(1), mix(2)};
}

double ColorScale::fraction(double value) const {
  if (std::isnan(value)) return value;
  return max > min ? (value - min) / (max - min) : 0.0;
}

Rgb ColorScale::operator()(double value) const { return viridis(fraction(value)); }

ColorScale scale_of(const std::vector<const std::vector<double>*>& arrays) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* a : arrays)
    for (double v : *a)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  if (!std::isfinite(lo)) return ColorScale{0, 1};
  return ColorScale{lo, hi > lo ? hi : lo + 1e-9};
}

}  // namespace coxa::report
