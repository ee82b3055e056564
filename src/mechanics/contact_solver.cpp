// The single analysis of one pose (physics.md section 3): the shared per-pose code of the sweep
// (src/pose/pose_solve.hpp - the same active-set loop, pruning rule, cycle handling
// and statuses) run on the host over the tables of the unmoved model, every triangle a spring.
//
// Start with every spring active; solve K_active U = F; deactivate active springs in tension
// and re-activate inactive springs that the new displacement would compress; repeat until the
// set is unchanged. The outputs only a single analysis reports (shear stresses, transmitted
// force, equilibrium residual) are computed here from the final set and displacement.
#include "coxa/contact_solver.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "coxa/error.hpp"
#include "coxa/osteotomy.hpp"
#include "pose/sweep_tables.hpp"

namespace coxa {

std::string to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::ok: return "ok";
    case SolveStatus::no_contact: return "no_contact";
    case SolveStatus::zero_stiffness_mode: return "zero_stiffness_mode";
    case SolveStatus::singular: return "singular";
    case SolveStatus::not_converged: return "not_converged";
    case SolveStatus::cycling: return "cycling";
    case SolveStatus::no_springs: return "no_springs";
  }
  return "unknown";
}

std::string solve_status_names() {
  std::string out;
  for (int i = 0; i <= static_cast<int>(SolveStatus::no_springs); ++i) {
    if (i) out += ",";
    out += fmt::format("{}:{}", i, to_string(static_cast<SolveStatus>(i)));
  }
  return out;
}

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

// The tables of the model as it is: the reference point G as the rotation centre, no moving
// rows (rows in model order), solved at the identity pose.
SweepTables unmoved_tables(const JointModel& model, const MechanicsParams& p) {
  Fragment fixed;
  fixed.cut.center_mm = model.pelvis_reference_mm;
  fixed.triangle_moves.assign(model.surface.size(), 0);
  SweepTables t = build_sweep_tables(model, fixed, p, JointSurfaceConfig{});
  t.scalars.sums_update = p.update == PruneUpdate::subtract ? detail::kSumsMove : detail::kSumsRebuild;
  return t;
}

// Every triangle's spring weight 1/h - the constant thickness, or the measured one raised to
// min_thickness_mm (the sweep's rule, detail::weight_of_gap) - whatever its gap or facing:
// the model's joint surface is the contact.
std::vector<double> unmoved_weights(const JointSurface& s, const detail::PoseTablesView& v,
                                    const MechanicsParams& p) {
  std::vector<double> w(s.size());
  if (!p.constant_thickness_mm && s.size() > 0 && s.thickness_mm.size() != s.size())
    throw InputError("joint model: no measured thickness; set material.thickness to a number");
  for (std::size_t e = 0; e < s.size(); ++e) {
    const double measured = p.constant_thickness_mm ? 0.0 : s.thickness_mm[e];
    w[e] = detail::weight_of_gap(v, measured);
    const double h = std::isnan(measured) ? measured : 1.0 / w[e];
    if (!(h > 0.0) || !std::isfinite(h))
      throw InputError(fmt::format("joint model: triangle {} has thickness {} mm; expected > 0",
                                   e, h));
  }
  return w;
}

// What solve_contact needs of the shared loop beyond its totals (detail::NoPoseTrace says when
// each is called): the zero-mode ratio of the last pass checked, the springs brought back,
// the final displacement.
struct ContactTrace {
  ContactResult& r;
  Vec6 u = Vec6::Zero();

  void pass_begun(const detail::PoseTablesView& v, const detail::PoseFrame& f,
                  const detail::PoseSums& s, const detail::PoseLoop& L) {
    if (L.it <= v.max_iterations) r.stiffness_ratio = detail::pose_zero_mode_ratio(v, f, s);
  }
  void moving(const detail::PoseTablesView& v, const detail::PoseBits& bits, const detail::PoseLoop& L) {
    int was = 0;
    for (int wi = 0; wi < detail::bit_words(v.n); ++wi) {
      const std::uint32_t act = bits.active[wi * bits.stride], nx = bits.next[wi * bits.stride];
      r.reactivations += detail::bit_count(nx & ~act);
      was += detail::bit_count(act);
    }
    spdlog::trace("active-set pass {}: {} active -> {} ({} changes, single={}, largest "
                  "violation {:.3g} of max |delta_n| {:.3g})",
                  L.it, was, L.tally.n_next, L.tally.changes, L.single, L.tally.worst, L.scale);
  }
  void ended(const detail::PoseLoop& L) {
    for (int i = 0; i < 6; ++i) u[i] = L.u[i];
  }
};

// The per-triangle stresses of the final set, the transmitted force and the equilibrium
// residual (physics.md section 3).
void fill_outputs(const JointModel& model, const SweepTables& t, const detail::PoseTablesView& v,
                  const detail::PoseFrame& frame, const std::vector<double>& w, const MechanicsParams& p,
                  const Vec6& load, const double* k_full, const Vec6& gap_load, ContactResult& r) {
  const JointSurface& s = model.surface;
  const detail::Disp6 u = detail::disp_of(r.displacement.data());
  const Eigen::Vector3d tr = r.displacement.head<3>(), th = r.displacement.tail<3>();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double area = 0.0, second = 0.0;
  for (std::size_t e = 0; e < s.size(); ++e) {
    if (!r.active[e]) continue;
    Eigen::Vector3d t1, t2;
    s.local_frame(e, t1, t2);
    const Eigen::Vector3d c(v.ox[e], v.oy[e], v.oz[e]);  // centroid - G
    const Eigen::Vector3d up = tr + th.cross(c);
    // delta is linear over a flat triangle, so centroid values are triangle means and these
    // stresses times the area are the exact spring forces. The pressure is the shared loop's
    // (kn_h w_e (delta_e - g_e), loop_pressures: detail::row_strain, g = 0 unless the articular
    // gap), so the totals it returned are these pressures'.
    const detail::GapHeads heads{{frame.head_moving[0], frame.head_moving[1], frame.head_moving[2]},
                                 {frame.head_fixed[0], frame.head_fixed[1], frame.head_fixed[2]}};
    r.pressure_mpa[e] = v.kn_h * w[e] * detail::row_strain(v, static_cast<int>(e), u, u, heads);
    r.shear_x_mpa[e] = t.ks_h * w[e] * t1.dot(up);
    r.shear_y_mpa[e] = t.ks_h * w[e] * t2.dot(up);
    force += s.area_mm2[e] *
             (r.pressure_mpa[e] * s.normal[e] + r.shear_x_mpa[e] * t1 + r.shear_y_mpa[e] * t2);
    mean += s.area_mm2[e] * c;
    second += s.area_mm2[e] * c.squaredNorm();
    area += s.area_mm2[e];
  }
  r.contact_force_n = force;
  const double f = p.force_n.norm();
  double residual = f > 0 ? (force - p.force_n).norm() / f : 0.0;
  if (p.dofs == PelvisDofs::all) {
    // Moment balance about G through the exact element stiffnesses (the moment of the linear
    // traction field is quadratic, so the centroid values alone would not be exact).
    const Eigen::Matrix<double, 6, 6> k =
        Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(k_full);
    // The springs' wrench is K U less the articular gap's load (K_A U = F + gap load).
    const Vec6 wrench = k * r.displacement - gap_load;
    // Scale by the contact's own extent (RMS distance from its centroid), not by |P - G|, so
    // a distant reference point does not dilute the residual.
    const double extent =
        area > 0 ? std::sqrt(std::max(second / area - (mean / area).squaredNorm(), 0.0)) : 1.0;
    const double scale = f * std::max(extent, 1.0);
    if (scale > 0) residual = std::max(residual, (wrench.tail<3>() - load.tail<3>()).norm() / scale);
  }
  r.equilibrium_residual = residual;
}

std::string status_message(SolveStatus status, const ContactResult& r, const MechanicsParams& p,
                           int active_springs) {
  switch (status) {
    case SolveStatus::ok: return "";
    case SolveStatus::no_springs: return "the joint surface has no triangles";
    case SolveStatus::no_contact: return "every spring is in tension: the load pulls the joint apart";
    case SolveStatus::zero_stiffness_mode:
      return fmt::format(
          "the contact cannot resist {} (stiffness ratio {:.3g} < solver.zero_mode_ratio {:.3g});"
          " with normal-only springs on a spherical joint use dofs.pelvis = \"translation\" or "
          "springs.model = \"kawai\"",
          p.dofs == PelvisDofs::all ? "a rotation or translation" : "a translation",
          r.stiffness_ratio, p.zero_mode_ratio);
    case SolveStatus::singular:
      return fmt::format("the stiffness matrix of {} active springs is not positive definite",
                         active_springs);
    case SolveStatus::not_converged:
      return fmt::format("the active set still changed after {} passes (solver.max_iterations)",
                         p.max_iterations);
    case SolveStatus::cycling:
      return fmt::format("the active set returned to an earlier state after {} passes", r.iterations);
  }
  return "unknown status";
}

}  // namespace

ContactResult solve_contact(const JointModel& model, const MechanicsParams& p) {
  const SweepTables tables = unmoved_tables(model, p);  // checks the parameters
  const detail::PoseTablesView v = tables.view();
  const JointSurface& s = model.surface;
  const std::size_t m = s.size();
  ContactResult r;
  r.pressure_mpa.assign(m, 0.0);
  r.shear_x_mpa.assign(m, 0.0);
  r.shear_y_mpa.assign(m, 0.0);
  r.active.assign(m, 0);
  const std::vector<double> w = unmoved_weights(s, v, p);

  const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero[3] = {0, 0, 0};
  const detail::PoseFrame frame = detail::make_pose_frame(v, identity, zero);
  const std::size_t words = static_cast<std::size_t>(detail::bit_words(v.n));
  std::vector<std::uint32_t> bit_words(3 * words, 0u);
  const detail::PoseBits bits{bit_words.data(), bit_words.data() + words,
                              bit_words.data() + 2 * words, 1};
  std::vector<double> delta(m, 0.0);
  detail::PoseSums sums;
  detail::pose_sums_of_weights(v, frame, bits, w.data(), sums);
  detail::PoseTotals totals;
  ContactTrace trace{r};
  detail::pose_iterate(v, frame, bits, sums, w.data(), totals, nullptr, delta.data(), 0, trace);

  r.status = totals.status;
  r.iterations = totals.iterations;
  r.ambiguous_springs = totals.ambiguous_springs;
  r.message = status_message(r.status, r, p, sums.active);
  if (r.status != SolveStatus::ok) return r;  // no set, displacement or pressures to report
  for (std::size_t e = 0; e < m; ++e) r.active[e] = (bits.active[e / 32] >> (e % 32)) & 1u;
  r.displacement = trace.u;
  r.peak_pressure_mpa = totals.peak_pressure_mpa;
  r.mean_pressure_mpa = totals.mean_pressure_mpa;
  r.contact_area_mm2 = totals.contact_area_mm2;
  Vec6 load;
  load.head<3>() = p.force_n;
  load.tail<3>() = (p.force_point_mm - model.pelvis_reference_mm).cross(p.force_n);
  double k_full[36];
  detail::rotated_sum(sums.k_move, sums.k_fix, frame.r, k_full);
  Vec6 gap_load;  // every row is fixed here (unmoved_tables)
  for (int i = 0; i < 6; ++i) gap_load[i] = sums.gap_fix[i];
  fill_outputs(model, tables, v, frame, w, p, load, k_full, gap_load, r);
  return r;
}

}  // namespace coxa
