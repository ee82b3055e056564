#include "mechanics/element_table.hpp"

#include <fmt/format.h>

#include <cmath>

#include "coxa/detail/element_stiffness.hpp"
#include "coxa/detail/spring_constants.hpp"
#include "coxa/error.hpp"

namespace coxa::mechanics {

namespace {
detail::Vec3 v3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Circumcentre of a triangle. For a triangle whose corners lie on a sphere, the line through
// it along the facet normal passes exactly through the sphere's centre; that is what makes
// the zero-stiffness check exact on meshed spheres. Falls back to the centroid for slivers.
Eigen::Vector3d circumcentre(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a;
  const Eigen::Vector3d n = ab.cross(ac);
  const double n2 = n.squaredNorm();
  const Eigen::Vector3d centroid = (a + b + c) / 3.0;
  if (!(n2 > 0.0)) return centroid;
  const Eigen::Vector3d p =
      a + (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) / (2.0 * n2);
  const double longest = std::max({ab.norm(), ac.norm(), (c - b).norm()});
  return (p - centroid).norm() <= longest ? p : centroid;
}
}  // namespace

ElementTable build_element_table(const JointModel& model, const MechanicsParams& params) {
  return build_element_table(model, params, model.pelvis_reference_mm);
}

ElementTable build_element_table(const JointModel& model, const MechanicsParams& params,
                                 const Eigen::Vector3d& reference_mm) {
  const JointSurface& s = model.surface;
  const std::size_t m = s.size();
  const double kn_h = detail::normal_modulus_mpa(params.youngs_modulus_mpa, params.poisson_ratio);
  const double ks_h = params.springs == SpringModel::kawai
                          ? detail::shear_modulus_mpa(params.youngs_modulus_mpa,
                                                      params.poisson_ratio)
                          : 0.0;
  const Eigen::Vector3d& g = reference_mm;
  ElementTable t;
  t.stiffness.resize(m);
  t.kn.resize(m);
  t.ks.resize(m);
  t.centroid_offset.resize(m);
  t.check_offset.resize(m);
  for (std::size_t e = 0; e < m; ++e) {
    if (!params.constant_thickness_mm && s.thickness_mm.size() != m)
      throw InputError("joint model: no measured thickness; set material.thickness to a number");
    const double h = params.constant_thickness_mm
                         ? *params.constant_thickness_mm
                         : std::max(s.thickness_mm[e], params.min_thickness_mm);
    if (!(h > 0.0) || !std::isfinite(h))
      throw InputError(fmt::format("joint model: triangle {} has thickness {} mm; expected > 0",
                                   e, h));
    t.kn[e] = kn_h / h;
    t.ks[e] = ks_h / h;
    const Eigen::Vector3d a = s.vertex(e, 0), b = s.vertex(e, 1), c = s.vertex(e, 2);
    detail::element_stiffness(v3(a), v3(b), v3(c), v3(s.normal[e]), s.area_mm2[e], t.kn[e],
                              t.ks[e], v3(g), t.stiffness[e].data());
    t.centroid_offset[e] = (a + b + c) / 3.0 - g;
    t.check_offset[e] = circumcentre(a, b, c) - g;
  }
  return t;
}

}  // namespace coxa::mechanics
