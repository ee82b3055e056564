// Spring stiffness per unit area of a confined elastic layer (physics.md section 2,
// elastic-foundation model after Bei & Fregly 2004). E in MPa, h in mm -> N/mm^3.
#pragma once
#include "pose/hd.hpp"

namespace coxa::detail {

// Normal stiffness per unit area times thickness [MPa]: E (1 - nu) / ((1 + nu)(1 - 2 nu)).
COXA_HD double normal_modulus_mpa(double youngs_modulus_mpa, double poisson_ratio) {
  const double nu = poisson_ratio;
  return youngs_modulus_mpa * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
}

// Shear stiffness per unit area times thickness [MPa]: the shear modulus E / (2 (1 + nu)).
COXA_HD double shear_modulus_mpa(double youngs_modulus_mpa, double poisson_ratio) {
  return youngs_modulus_mpa / (2.0 * (1.0 + poisson_ratio));
}

}  // namespace coxa::detail
