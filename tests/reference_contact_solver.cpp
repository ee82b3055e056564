// The test oracle of solve_contact: the direct Eigen active-set solve that solve_contact was
// before it became a host call of the shared per-pose code (src/pose/pose_loop.hpp).
// Kept as it was - std::vector sets, a hash set of the sets seen, the element table and the
// zero-stiffness check assembled from scratch each pass - so that the equivalence test
// (tests/unit/test_solver_equivalence.cpp) compares two independent implementations of the
// same rules. Only kAmbiguousFraction and the statuses are read from the shared code.
#include "reference_contact_solver.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string_view>
#include <unordered_set>

#include "pose/cholesky.hpp"
#include "pose/element_stiffness.hpp"
#include "pose/packed_sym6.hpp"
#include "pose/pose_loop.hpp"
#include "pose/spring_constants.hpp"
#include "pose/zero_mode_check.hpp"
#include "coxa/error.hpp"
#include "coxa/contact_solver.hpp"

namespace coxa::reference {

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
  const JointSurface& s = model.surface;
  const std::size_t m = s.size();
  const double kn_h = detail::normal_modulus_mpa(params.youngs_modulus_mpa, params.poisson_ratio);
  const double ks_h = params.springs == SpringModel::kawai
                          ? detail::shear_modulus_mpa(params.youngs_modulus_mpa,
                                                      params.poisson_ratio)
                          : 0.0;
  const Eigen::Vector3d& g = model.pelvis_reference_mm;
  ElementTable t;
  t.stiffness.resize(m);
  t.kn.resize(m);
  t.ks.resize(m);
  t.centroid_offset.resize(m);
  t.check_offset.resize(m);
  check_initial_gap(params, model);
  const bool articular = params.initial_gap == InitialGap::articular;
  t.gap.assign(m, 0.0);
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
    if (articular) t.gap[e] = s.initial_gap_mm[e];
  }
  return t;
}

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

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

// Assembles the packed stiffness of the active springs.
void assemble(const ElementTable& t, const std::vector<std::uint8_t>& active, double* k) {
  std::fill(k, k + detail::packed6_size, 0.0);
  for (std::size_t e = 0; e < active.size(); ++e) {
    if (!active[e]) continue;
    const double* ke = t.stiffness[e].data();
    for (int i = 0; i < detail::packed6_size; ++i) k[i] += ke[i];
  }
}

// Adds sign * K_e to k for every spring whose state differs between `from` and `to`.
void update_by_difference(const ElementTable& t, const std::vector<std::uint8_t>& from,
                          const std::vector<std::uint8_t>& to, double* k) {
  for (std::size_t e = 0; e < from.size(); ++e) {
    if (from[e] == to[e]) continue;
    const double sign = to[e] ? 1.0 : -1.0;
    const double* ke = t.stiffness[e].data();
    for (int i = 0; i < detail::packed6_size; ++i) k[i] += sign * ke[i];
  }
}

// Solves the n x n leading block of packed k for the load wrench; false if not SPD.
bool solve_dofs(const double* packed, int n, const Vec6& load, Vec6& u) {
  double full6[36];
  detail::unpack_sym(packed, 6, full6);
  double a[36];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a[i * n + j] = full6[i * 6 + j];
  if (!detail::cholesky_factor(a, n)) return false;
  double b[6];
  for (int i = 0; i < n; ++i) b[i] = load[i];
  detail::cholesky_solve(a, n, b);
  u.setZero();
  for (int i = 0; i < n; ++i) u[i] = b[i];
  return std::isfinite(u.squaredNorm());
}

// Normal relative displacement at every centroid less the initial separation:
// n . (u + theta x r) - g, mm (> 0: compression).
void normal_gaps(const JointSurface& s, const ElementTable& t, const Vec6& u,
                 std::vector<double>& delta_n) {
  const Eigen::Vector3d tr = u.head<3>(), th = u.tail<3>();
  for (std::size_t e = 0; e < s.size(); ++e)
    delta_n[e] = s.normal[e].dot(tr + th.cross(t.centroid_offset[e])) - t.gap[e];
}

// The wrench the initial separations add to the load of the active springs: the minimum of
// sum_e 1/2 kn_e A_e (b_e . U - g_e)^2 - F . U, b_e = [n, r x n], is K U = F + sum kn A g b.
Vec6 gap_wrench(const JointSurface& s, const ElementTable& t, const std::vector<std::uint8_t>& active) {
  Vec6 w = Vec6::Zero();
  for (std::size_t e = 0; e < s.size(); ++e) {
    if (!active[e] || t.gap[e] == 0.0) continue;
    const double f = t.kn[e] * s.area_mm2[e] * t.gap[e];
    w.head<3>() += f * s.normal[e];
    w.tail<3>() += f * t.centroid_offset[e].cross(s.normal[e]);
  }
  return w;
}

// Reduces `next` to `active` with only its largest change kept: the one spring, among those
// whose state would change, with the largest |delta_n| (a principal-pivoting step).
void keep_largest_change(const std::vector<std::uint8_t>& active,
                         const std::vector<double>& delta_n, std::vector<std::uint8_t>& next) {
  std::size_t worst = active.size();
  double worst_violation = -1.0;
  for (std::size_t e = 0; e < active.size(); ++e)
    if (next[e] != active[e] && std::abs(delta_n[e]) > worst_violation) {
      worst_violation = std::abs(delta_n[e]);
      worst = e;
    }
  next = active;
  if (worst < active.size()) next[worst] = !active[worst];
}

struct SetHash {
  std::size_t operator()(const std::vector<std::uint8_t>& v) const {
    return std::hash<std::string_view>()(
        std::string_view(reinterpret_cast<const char*>(v.data()), v.size()));
  }
};

void fill_outputs(const JointModel& model, const ElementTable& t, const MechanicsParams& p,
                  const Vec6& load, const double* k_packed, ContactResult& r) {
  const JointSurface& s = model.surface;
  const Eigen::Vector3d tr = r.displacement.head<3>(), th = r.displacement.tail<3>();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  double area = 0.0, weighted = 0.0, peak = 0.0;
  for (std::size_t e = 0; e < s.size(); ++e) {
    if (!r.active[e]) continue;
    Eigen::Vector3d t1, t2;
    s.local_frame(e, t1, t2);
    const Eigen::Vector3d up = tr + th.cross(t.centroid_offset[e]);
    // delta is linear over a flat triangle, so centroid values are triangle means and these
    // stresses times the area are the exact spring forces.
    r.pressure_mpa[e] = t.kn[e] * (s.normal[e].dot(up) - t.gap[e]);
    r.shear_x_mpa[e] = t.ks[e] * t1.dot(up);
    r.shear_y_mpa[e] = t.ks[e] * t2.dot(up);
    force += s.area_mm2[e] *
             (r.pressure_mpa[e] * s.normal[e] + r.shear_x_mpa[e] * t1 + r.shear_y_mpa[e] * t2);
    area += s.area_mm2[e];
    weighted += s.area_mm2[e] * r.pressure_mpa[e];
    peak = std::max(peak, r.pressure_mpa[e]);
  }
  r.contact_force_n = force;
  r.contact_area_mm2 = area;
  r.mean_pressure_mpa = area > 0 ? weighted / area : 0.0;
  r.peak_pressure_mpa = peak;
  const double f = p.force_n.norm();
  double residual = f > 0 ? (force - p.force_n).norm() / f : 0.0;
  if (p.dofs == PelvisDofs::all) {
    // Moment balance about G through the exact element stiffnesses (the moment of the linear
    // traction field is quadratic, so the centroid values alone would not be exact).
    double full[36];
    detail::unpack_sym(k_packed, 6, full);
    const Eigen::Matrix<double, 6, 6> k =
        Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(full);
    const Vec6 wrench = k * r.displacement - gap_wrench(s, t, r.active);
    // Scale by the contact's own extent (RMS distance from its centroid), not by |P - G|, so
    // a distant reference point does not dilute the residual.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double a = 0.0, second = 0.0;
    for (std::size_t e = 0; e < s.size(); ++e)
      if (r.active[e]) {
        mean += s.area_mm2[e] * t.centroid_offset[e];
        second += s.area_mm2[e] * t.centroid_offset[e].squaredNorm();
        a += s.area_mm2[e];
      }
    const double extent = a > 0 ? std::sqrt(std::max(second / a - (mean / a).squaredNorm(), 0.0)) : 1.0;
    const double scale = f * std::max(extent, 1.0);
    if (scale > 0) residual = std::max(residual, (wrench.tail<3>() - load.tail<3>()).norm() / scale);
  }
  r.equilibrium_residual = residual;
}

}  // namespace

ContactResult solve_contact(const JointModel& model, const MechanicsParams& p) {
  validate(p);  // config's rules, as solve_contact
  const JointSurface& s = model.surface;
  const std::size_t m = s.size();
  ContactResult r;
  r.pressure_mpa.assign(m, 0.0);
  r.shear_x_mpa.assign(m, 0.0);
  r.shear_y_mpa.assign(m, 0.0);
  r.active.assign(m, 0);
  if (m == 0) {
    r.status = SolveStatus::no_springs;
    r.message = "the joint surface has no triangles";
    return r;
  }
  const ElementTable table = build_element_table(model, p);
  const int n = p.dofs == PelvisDofs::all ? 6 : 3;
  Vec6 load;
  load.head<3>() = p.force_n;
  load.tail<3>() = (p.force_point_mm - model.pelvis_reference_mm).cross(p.force_n);

  std::vector<std::uint8_t> active(m, 1), next(m, 0);
  std::vector<double> delta_n(m, 0.0);
  std::unordered_set<std::vector<std::uint8_t>, SetHash> seen;
  double k[detail::packed6_size];
  assemble(table, active, k);
  Vec6 u = Vec6::Zero();
  bool converged = false;
  bool single_change = false;
  for (int it = 1; it <= p.max_iterations; ++it) {
    r.iterations = it;
    seen.insert(active);
    r.stiffness_ratio = stiffness_ratio(model, table, active, p.dofs);
    if (r.stiffness_ratio < p.zero_mode_ratio) {
      r.status = SolveStatus::zero_stiffness_mode;
      r.message = fmt::format(
          "the contact cannot resist {} (stiffness ratio {:.3g} < solver.zero_mode_ratio {:.3g});"
          " with normal-only springs on a spherical joint use dofs.pelvis = \"translation\" or "
          "springs.model = \"kawai\"",
          n == 6 ? "a rotation or translation" : "a translation", r.stiffness_ratio,
          p.zero_mode_ratio);
      return r;
    }
    if (!solve_dofs(k, n, load + gap_wrench(s, table, active), u)) {
      r.status = SolveStatus::singular;
      r.message = fmt::format("the stiffness matrix of {} active springs is not positive definite",
                              std::count(active.begin(), active.end(), 1));
      return r;
    }
    normal_gaps(s, table, u, delta_n);
    // Hysteresis at the contact boundary: a whole triangle is in or out, judged at its
    // centroid, so a boundary triangle can be inadmissible both ways (compressed when out,
    // in tension when in) by a tiny amount; such springs keep their state.
    double scale = 0.0;
    for (double d : delta_n) scale = std::max(scale, std::abs(d));
    const double eps = std::max(p.contact_tolerance, 1e-12) * scale;
    std::size_t n_active = 0;
    for (std::size_t e = 0; e < m; ++e) {
      next[e] = active[e] ? (delta_n[e] >= -eps) : (delta_n[e] > eps);
      n_active += next[e];
    }
    if (single_change && next != active) {
      // Fallback after a cycle: change only the spring with the largest violation (a
      // principal-pivoting step), which cannot jump back and forth between two large sets.
      keep_largest_change(active, delta_n, next);
      n_active = static_cast<std::size_t>(std::count(next.begin(), next.end(), 1));
    }
    if (spdlog::should_log(spdlog::level::trace)) {
      std::size_t changes = 0, was = 0;
      for (std::size_t e = 0; e < m; ++e) {
        changes += next[e] != active[e];
        was += active[e];
      }
      double worst = 0;
      for (std::size_t e = 0; e < m; ++e)
        if (next[e] != active[e]) worst = std::max(worst, std::abs(delta_n[e]));
      spdlog::trace("active-set pass {}: {} active -> {} ({} changes, single={}, largest "
                    "violation {:.3g} of max |delta_n| {:.3g})",
                    it, was, n_active, changes, single_change, worst, scale);
    }
    if (n_active == 0) {
      r.status = SolveStatus::no_contact;
      r.message = "every spring is in tension: the load pulls the joint apart";
      return r;
    }
    if (next == active) {
      converged = true;
      break;
    }
    if (seen.count(next)) {
      // A cycle. When the springs that keep changing barely violate their state (boundary
      // triangles inadmissible both ways, judged at the centroid), the current set is the
      // answer to within that violation: accept it and count them as ambiguous.
      double worst = 0.0;
      std::size_t changes = 0;
      for (std::size_t e = 0; e < m; ++e)
        if (next[e] != active[e]) {
          worst = std::max(worst, std::abs(delta_n[e]));
          ++changes;
        }
      if (worst <= detail::kAmbiguousFraction * scale) {
        r.ambiguous_springs = static_cast<int>(changes);
        converged = true;
        break;
      }
      if (single_change) {
        r.status = SolveStatus::cycling;
        r.message = fmt::format("the active set returned to an earlier state after {} passes", it);
        return r;
      }
      // The all-at-once update cycles with large violations: continue one spring at a time
      // (largest violation first) from the current set.
      single_change = true;
      seen.clear();
      seen.insert(active);
      keep_largest_change(active, delta_n, next);
    }
    for (std::size_t e = 0; e < m; ++e) r.reactivations += next[e] && !active[e];
    if (p.update == PruneUpdate::subtract)
      update_by_difference(table, active, next, k);  // the seed's way: subtract K_e
    else
      assemble(table, next, k);
    active.swap(next);
  }
  if (!converged) {
    r.status = SolveStatus::not_converged;
    r.message = fmt::format("the active set still changed after {} passes (solver.max_iterations)",
                            p.max_iterations);
    return r;
  }
  r.active = active;
  r.displacement = u;
  fill_outputs(model, table, p, load, k, r);
  return r;
}

}  // namespace coxa::reference
