// The acetabular depth of a surface mesh seen from the femoral head centre: one ray per
// direction against a DirectionalIndex built about that centre. Shared by the pre-operative
// mesh coverage (mesh_coverage.cpp) and the per-pose depth maps of a mesh model
// (osteotomy/pose_coverage.cpp), so both see the same first hit.
#pragma once
#include <Eigen/Core>

#include "coxa/geometry.hpp"

namespace coxa::detail {

// Distance from `center_mm` along the unit `direction` to the first triangle of the indexed
// mesh, or -1 where the ray misses it (the AcetabularDepth convention).
inline double mesh_depth(const DirectionalIndex& index, const Eigen::Vector3d& center_mm,
                         const Eigen::Vector3d& direction) {
  const auto t = index.first_hit(center_mm, direction, center_mm + direction);
  return t ? *t : -1.0;
}

}  // namespace coxa::detail
