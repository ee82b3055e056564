// The sweep's triangle tables (src/pose/sweep_tables.hpp): what every pose of one model
// and fragment shares, computed once on the host (and copied once to a GPU).
#include "pose/sweep_tables.hpp"

#include <algorithm>
#include <cmath>

#include "pose/element_stiffness.hpp"
#include "pose/spring_constants.hpp"
#include "coxa/units.hpp"

namespace coxa {

namespace {
detail::Vec3 v3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// splitmix64: a fixed, well-mixed key per row, so cycle detection is reproducible.
std::uint64_t mix_key(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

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

detail::PoseTablesView SweepTables::view() const {
  detail::PoseTablesView v = scalars;
  v.n = n;
  v.n_moving = n_moving;
  v.k_hat = k_table.data();
  v.k_check = k_table.data() + 21;
  v.k_row_stride = 42;
  v.b_normal = b_normal.data();
  v.ox = ox.data(), v.oy = oy.data(), v.oz = oz.data();
  v.nx = nx.data(), v.ny = ny.data(), v.nz = nz.data();
  v.cx = cx.data(), v.cy = cy.data(), v.cz = cz.data();
  v.area_mm2 = area_mm2.data();
  v.thickness_mm = thickness_mm.empty() ? nullptr : thickness_mm.data();
  v.radial0_mm = radial0_mm.data();
  v.cartilage_mm = cartilage_mm.empty() ? nullptr : cartilage_mm.data();
  v.max_length_mm = max_length_mm.empty() ? nullptr : max_length_mm.data();
  v.facing0 = facing0.data();
  v.set_key = set_key.data();
  v.model_index = model_index.data();
  return v;
}

SweepTables build_sweep_tables(const JointModel& model, const Fragment& fragment,
                               const MechanicsParams& params, const JointSurfaceConfig& config) {
  validate(params);  // config's rules (contact_solver.hpp)
  check_initial_gap(params, model);
  const JointSurface& s = model.surface;
  const std::size_t n = s.size();
  SweepTables t;
  const Eigen::Vector3d o = fragment.cut.center_mm;
  const double kn_h = detail::normal_modulus_mpa(params.youngs_modulus_mpa, params.poisson_ratio);
  const double ks_h = params.springs == SpringModel::kawai
                          ? detail::shear_modulus_mpa(params.youngs_modulus_mpa, params.poisson_ratio)
                          : 0.0;
  // The spring constants' one conversion from the material (every solve reads them here).
  t.ks_h = ks_h;

  // Moving rows first, each group in model order.
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t e = 0; e < n; ++e) {
      const bool moves = fragment.triangle_moves.empty() || fragment.triangle_moves[e];
      if (moves == (pass == 0)) t.model_index.push_back(static_cast<std::int32_t>(e));
    }
  t.n = static_cast<int>(n);
  t.n_moving = static_cast<int>(fragment.triangle_moves.empty()
                                    ? n
                                    : std::count(fragment.triangle_moves.begin(),
                                                 fragment.triangle_moves.end(), 1));
  t.k_table.assign(n * 42, 0.0);
  t.b_normal.resize(n * 6);
  for (auto* v : {&t.ox, &t.oy, &t.oz, &t.nx, &t.ny, &t.nz, &t.cx, &t.cy, &t.cz, &t.area_mm2,
                  &t.radial0_mm, &t.facing0})
    v->resize(n);
  if (!s.thickness_mm.empty()) t.thickness_mm.resize(n);
  // The articular gap moves with the spring length (detail::row_gap_at): keep what does not
  // move, the cartilage c = h0 - g0 (a model with a gap has a thickness: validate_joint_model).
  const bool gap = params.initial_gap == InitialGap::articular;
  if (gap) t.cartilage_mm.resize(n);
  const bool has_gap = !s.initial_gap_mm.empty();
  if (has_gap) t.max_length_mm.resize(n);
  t.set_key.resize(n);
  for (std::size_t row = 0; row < n; ++row) {
    const auto e = static_cast<std::size_t>(t.model_index[row]);
    double* k = t.k_table.data() + row * 42;
    // The exact element matrix and the check spring at the circumcentre, about o, h = 1.
    const Eigen::Vector3d a = s.vertex(e, 0), b = s.vertex(e, 1), cc = s.vertex(e, 2);
    const Eigen::Vector3d& nn = s.normal[e];
    detail::element_stiffness(v3(a), v3(b), v3(cc), v3(nn), s.area_mm2[e], kn_h, ks_h, v3(o), k);
    const Eigen::Vector3d check = circumcentre(a, b, cc) - o;
    detail::add_point_stiffness(v3(check), v3(nn), kn_h, ks_h, s.area_mm2[e], k + 21);
    const Eigen::Vector3d c = (a + b + cc) / 3.0 - o;
    const Eigen::Vector3d rn = c.cross(nn);
    const double bn[6] = {nn.x(), nn.y(), nn.z(), rn.x(), rn.y(), rn.z()};
    std::copy(bn, bn + 6, t.b_normal.data() + row * 6);
    t.ox[row] = c.x(), t.oy[row] = c.y(), t.oz[row] = c.z();
    t.nx[row] = nn.x(), t.ny[row] = nn.y(), t.nz[row] = nn.z();
    t.cx[row] = check.x(), t.cy[row] = check.y(), t.cz[row] = check.z();
    t.area_mm2[row] = s.area_mm2[e];
    if (!t.thickness_mm.empty()) t.thickness_mm[row] = s.thickness_mm[e];
    if (gap) t.cartilage_mm[row] = s.thickness_mm[e] - s.initial_gap_mm[e];
    if (has_gap) t.max_length_mm[row] = spring_length_limit_mm(model, e, config);
    const Eigen::Vector3d centroid = s.centroid(e);
    t.radial0_mm[row] = (centroid - model.head_center_mm).norm();
    t.facing0[row] = nn.dot((model.head_center_mm - centroid).normalized());
    t.set_key[row] = mix_key(row);
  }
  detail::PoseTablesView& v = t.scalars;
  for (int i = 0; i < 3; ++i) {
    v.center_mm[i] = o[i];
    v.head_center_mm[i] = model.head_center_mm[i];
    v.force_n[i] = params.force_n[i];
    v.force_point_mm[i] = params.force_point_mm[i];
  }
  v.head_radius_mm = model.head_radius_mm;
  v.max_gap_mm = config.max_gap_mm;
  v.cos_max_normal = std::cos(deg_to_rad(config.max_normal_angle_deg));
  v.constant_thickness_mm = params.constant_thickness_mm.value_or(0.0);
  v.min_thickness_mm = params.min_thickness_mm;
  v.kn_h = kn_h;
  v.ndof = params.dofs == PelvisDofs::all ? 6 : 3;
  v.contact_tolerance = params.contact_tolerance;
  v.zero_mode_ratio = params.zero_mode_ratio;
  v.max_iterations = params.max_iterations;
  return t;
}

void pose_transform(const Pose& pose, double* r9, double* t3) {
  const Eigen::Matrix3d r = pose_rotation(pose);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r9[i * 3 + j] = r(i, j);
    t3[i] = pose.translation_mm[i];
  }
}

PoseOutcome outcome_from_totals(const detail::PoseTotals& t) {
  PoseOutcome o;
  o.status = static_cast<SolveStatus>(t.status);
  o.iterations = t.iterations;
  o.ambiguous_springs = t.ambiguous_springs;
  o.peak_pressure_mpa = t.peak_pressure_mpa;  // a failed pose's NaN is the sweep driver's
  o.mean_pressure_mpa = t.mean_pressure_mpa;
  o.contact_area_mm2 = t.contact_area_mm2;
  return o;
}

}  // namespace coxa
