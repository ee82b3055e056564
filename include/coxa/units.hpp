// Units and physical constants. coxa works in mm, N, MPa (= N/mm^2); angles are degrees at
// every boundary a person sees and radians inside.
#pragma once
#include <numbers>

namespace coxa {

inline constexpr double standard_gravity_m_s2 = 9.80665;  // g_n, so 60 kg -> 588.4 N
inline constexpr double deg_per_rad = 180.0 / std::numbers::pi;

constexpr double deg_to_rad(double deg) { return deg / deg_per_rad; }
constexpr double rad_to_deg(double rad) { return rad * deg_per_rad; }

}  // namespace coxa
