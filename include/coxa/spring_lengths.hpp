// Spring lengths h over a joint surface, for the user to see thin and missing cartilage:
// the area-weighted percentiles and the share of the surface whose springs sit on the
// stiffness floor (material.min_thickness_mm, where k ~ 1/h stops growing). Both prepare paths
// (CT and meshes) report it; docs/physics.md ("Spring length") says why it matters.
#pragma once
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "coxa/model_types.hpp"

namespace coxa {

inline constexpr std::array<int, 5> spring_length_percentiles{5, 25, 50, 75, 95};
// Above this share of the joint-surface area on the floor, the pressure map reflects the floor
// more than the anatomy: the user is warned.
inline constexpr double floor_area_warning_pct = 5.0;

struct SpringLengthSummary {
  std::array<double, 5> percentile_mm{};  // by area, at spring_length_percentiles
  double floor_mm = 0;                    // material.min_thickness_mm
  std::size_t springs_on_floor = 0;       // h < floor_mm
  double area_on_floor_pct = 0;
  std::optional<std::string> warning;     // when area_on_floor_pct > floor_area_warning_pct
};

// The p-th percentile of `values` weighted by `weights` (the smallest value below which at
// least p % of the weight lies); 0 for no values.
double weighted_percentile(const std::vector<double>& values, const std::vector<double>& weights,
                           double p);

// The summary of the surface's measured thicknesses (an empty summary for a surface without).
SpringLengthSummary summarize_spring_lengths(const JointSurface& surface, double floor_mm);

}  // namespace coxa
