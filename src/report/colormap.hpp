// The colour scale of every pressure figure: a perceptually ordered map (viridis control
// points, linear between them) over [min, max] of the data, so a colour bar's end values are
// the data's own extremes.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace coxa::report {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

std::string hex(const Rgb& c);  // "#rrggbb"

// t in [0, 1] (clamped; NaN gives grey).
Rgb viridis(double t);

struct ColorScale {
  double min = 0, max = 1;
  // The colour of a value: min -> viridis(0), max -> viridis(1).
  Rgb operator()(double value) const;
  double fraction(double value) const;
};

// The scale spanning the finite values of one or more arrays (min == max widened by 1e-9 so
// the scale stays well defined; end values are the data's).
ColorScale scale_of(const std::vector<const std::vector<double>*>& arrays);

}  // namespace coxa::report
