// The range check of a solve's mechanical parameters, made by every table builder.
#pragma once
#include "coxa/contact_solver.hpp"

namespace coxa::mechanics {

// Throws ConfigError for invalid parameters (E <= 0, nu outside [0, 0.5), thickness <= 0).
void check_params(const MechanicsParams& params);

}  // namespace coxa::mechanics
