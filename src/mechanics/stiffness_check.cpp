#include "mechanics/stiffness_check.hpp"


#include "coxa/detail/element_stiffness.hpp"
#include "coxa/detail/packed_sym6.hpp"
#include "coxa/detail/zero_mode_check.hpp"

namespace coxa::mechanics {

double stiffness_ratio(const JointModel& model, const ElementTable& table,
                       const std::vector<std::uint8_t>& active, PelvisDofs dofs) {
  const JointSurface& s = model.surface;
  double packed[detail::packed6_size] = {};
  double area = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  double second_moment = 0.0;
  for (std::size_t e = 0; e < s.size(); ++e) {
    if (!active[e]) continue;
    const Eigen::Vector3d& r = table.check_offset[e];
    const Eigen::Vector3d& n = s.normal[e];
    detail::add_point_stiffness({r.x(), r.y(), r.z()}, {n.x(), n.y(), n.z()}, table.kn[e],
                                table.ks[e], s.area_mm2[e], packed);
    area += s.area_mm2[e];
    first_moment += s.area_mm2[e] * r;
    second_moment += s.area_mm2[e] * r.squaredNorm();
  }
  if (!(area > 0.0)) return 0.0;
  double full[36];
  detail::unpack_sym(packed, 6, full);
  return stiffness_ratio_from(full, area, first_moment, second_moment, dofs);
}

double stiffness_ratio_from(const double* k_full, double area, const Eigen::Vector3d& first,
                            double second, PelvisDofs dofs) {
  const double f[3] = {first.x(), first.y(), first.z()};
  return detail::zero_mode_ratio(k_full, area, f, second, dofs == PelvisDofs::all);
}

}  // namespace coxa::mechanics
