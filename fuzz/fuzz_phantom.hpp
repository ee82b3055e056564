// The smallest phantom CT the fuzz seeds are built from: a few kB per file, so every
// mutation is cheap, but still the phantom's real structure (bone, soft tissue, air).
#pragma once
#include "coxa/phantom.hpp"

namespace coxa::fuzz {

inline HuVolume tiny_phantom() {
  PhantomSpec spec;
  spec.nx = 12;
  spec.ny = 12;
  spec.nz = 4;
  spec.spacing_xy_mm = 6.0;  // 72 mm across: the head and socket still fall inside
  spec.spacing_z_mm = 6.0;
  return make_phantom(spec);
}

}  // namespace coxa::fuzz
