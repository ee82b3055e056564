// grid_value_count (coxa/sweep_limits.hpp).
#include "coxa/sweep_limits.hpp"

#include <cmath>

namespace coxa {

double grid_value_count(const GridRange& r) {
  if (!(r.step_deg > 0) || !(r.stop_deg >= r.start_deg) || !std::isfinite(r.start_deg) ||
      !std::isfinite(r.stop_deg))
    return 0.0;
  const double n = std::floor((r.stop_deg - r.start_deg) / r.step_deg + 1e-9) + 1.0;
  return std::isfinite(n) ? n : HUGE_VAL;
}

}  // namespace coxa
