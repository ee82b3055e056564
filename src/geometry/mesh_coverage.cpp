// Pre-operative coverage of a model built from meshes (coverage.hpp): the depth function is
// the pelvis surface's first hit from the head centre, and the angles come from
// measure_coverage, so a mesh model and a CT model share one set of definitions.
#include <fmt/format.h>

#include "coxa/coverage.hpp"
#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "geometry/mesh_depth.hpp"

namespace coxa {

Coverage measure_mesh_coverage(const JointModel& model, const JointSurfaceConfig& config) {
  if (model.pelvis_surface_mm.triangle_count() == 0)
    throw InputError("the joint model has no pelvis surface (/model/pelvis_surface); cannot "
                     "measure coverage from meshes");
  if (!(model.head_radius_mm > 0.0))
    throw InputError(fmt::format("femoral head radius {} mm; expected > 0 to measure coverage",
                                 model.head_radius_mm));
  const DirectionalIndex index(model.pelvis_surface_mm, model.head_center_mm);
  const Eigen::Vector3d c = model.head_center_mm;
  return measure_coverage(
      [&](const Eigen::Vector3d& d) { return detail::mesh_depth(index, c, d); },
      model.head_radius_mm, config.max_gap_mm);
}

}  // namespace coxa
