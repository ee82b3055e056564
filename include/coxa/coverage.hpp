// Femoral head coverage by the acetabulum (physics.md section 7), measured in the hip frame
// from where the acetabular bone surface lies around the femoral head. Definitions (also in
// docs/physics.md):
// - lce_deg: lateral centre-edge angle (Wiberg) in the coronal plane through the head centre:
//   from superior toward lateral, the last direction in which the acetabular surface still
//   covers the head (lies within joint_surface.max_gap_mm of it).
// - ace_deg: anterior centre-edge angle, the same in the sagittal plane toward anterior.
// - acetabular_index_deg: Tönnis angle in the coronal plane: the slope above horizontal of the
//   line from the medial end of the sourcil (the acetabular surface 45 degrees medial of
//   vertical) to the lateral edge (at lce_deg); positive when the lateral edge is higher.
// - head_coverage_pct: share of the femoral head's superior hemisphere (hip-frame z > 0)
//   covered by the acetabulum, by area.
#pragma once
#include <Eigen/Core>
#include <functional>

#include "coxa/config.hpp"       // JointSurfaceConfig
#include "coxa/model_types.hpp"  // Coverage, JointModel

namespace coxa {


// Distance from the head centre to the acetabular surface along a hip-frame unit direction,
// or a negative value where no acetabulum covers the head in that direction.
using AcetabularDepth = std::function<double(const Eigen::Vector3d& direction_hip)>;

// Does an acetabular depth cover the head? The acetabular surface lies beyond the head's
// surface by the joint space, at most max_gap_mm; or up to 3 mm inside it, where a CT too
// coarse to resolve the joint space (a 3 mm slice across the acetabular roof) leaves the two
// bones' labels meeting, or overlapping by the sub-voxel edge refinement, inside the joint.
inline constexpr double coverage_overlap_tolerance_mm = 3.0;
inline bool covers_head(double depth_mm, double head_radius_mm, double max_gap_mm) {
  return depth_mm > head_radius_mm - coverage_overlap_tolerance_mm &&
         depth_mm <= head_radius_mm + max_gap_mm;
}

// Measures coverage from a depth function; head_radius_mm and max_gap_mm decide "covered".
Coverage measure_coverage(const AcetabularDepth& depth, double head_radius_mm, double max_gap_mm);

// The pre-operative coverage of a model built from meshes: measure_coverage over the depth of
// model.pelvis_surface_mm seen from the head centre (the distance along the direction to the
// mesh's first hit, negative where the ray misses it), with the head radius of the model and
// config.max_gap_mm. Throws InputError when the model has no pelvis surface or no head radius.
Coverage measure_mesh_coverage(const JointModel& model, const JointSurfaceConfig& config);

}  // namespace coxa
