#include "mechanics/check_params.hpp"

#include <fmt/format.h>

#include <cmath>

#include "coxa/error.hpp"

namespace coxa::mechanics {

void check_params(const MechanicsParams& p) {
  if (!(p.youngs_modulus_mpa > 0.0) || !std::isfinite(p.youngs_modulus_mpa))
    throw ConfigError(fmt::format("material.youngs_modulus_mpa = {}; expected a finite value > 0",
                                  p.youngs_modulus_mpa));
  if (!(p.poisson_ratio >= 0.0 && p.poisson_ratio < 0.5))
    throw ConfigError(fmt::format("material.poisson_ratio = {}; expected 0 <= nu < 0.5 (0.5 "
                                  "would make the cartilage incompressible)",
                                  p.poisson_ratio));
  if (p.constant_thickness_mm &&
      (!(*p.constant_thickness_mm > 0.0) || !std::isfinite(*p.constant_thickness_mm)))
    throw ConfigError(fmt::format("material.thickness = {} mm; expected a finite value > 0",
                                  *p.constant_thickness_mm));
  if (!p.force_n.allFinite() || !p.force_point_mm.allFinite())
    throw ConfigError("the load vector or its point of application is not finite");
  if (p.max_iterations < 1)
    throw ConfigError(fmt::format("solver.max_iterations = {}; expected >= 1", p.max_iterations));
  if (!(p.contact_tolerance >= 0.0 && p.contact_tolerance <= 0.1))
    throw ConfigError(fmt::format("solver.contact_tolerance = {}; expected 0 <= tolerance <= 0.1",
                                  p.contact_tolerance));
  if (!(p.zero_mode_ratio > 0.0 && p.zero_mode_ratio < 1.0))
    throw ConfigError(
        fmt::format("solver.zero_mode_ratio = {}; expected 0 < ratio < 1", p.zero_mode_ratio));
}

}  // namespace coxa::mechanics
