// The batched sweep formulation (include/coxa/sweep_tables.hpp). The per-pose active-set
// logic mirrors solve_contact (same tolerance, cycle handling and statuses), so the two agree
// to rounding; tests compare them pose by pose.
#include "coxa/sweep_tables.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "coxa/detail/cholesky.hpp"
#include "coxa/detail/element_stiffness.hpp"
#include "coxa/detail/packed_sym6.hpp"
#include "coxa/detail/spring_constants.hpp"
#include "coxa/geometry.hpp"
#include "coxa/units.hpp"
#include "mechanics/element_table.hpp"
#include "mechanics/stiffness_check.hpp"

namespace coxa {

namespace {
detail::Vec3 v3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

Mat6 unpack(const double* packed) {
  double full[36];
  detail::unpack_sym(packed, 6, full);
  return Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(full);
}

void pack(const Mat6& k, double* packed) {
  int idx = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) packed[idx++] = k(i, j);
}

Mat6 rotate(const Mat6& k, const Eigen::Matrix3d& r) {
  Mat6 t = Mat6::Zero();
  t.topLeftCorner<3, 3>() = r;
  t.bottomRightCorner<3, 3>() = r;
  return t * k * t.transpose();
}

struct SetHash {
  std::size_t operator()(const std::vector<std::uint8_t>& v) const {
    return std::hash<std::string_view>()(
        std::string_view(reinterpret_cast<const char*>(v.data()), v.size()));
  }
};
}  // namespace

SweepTables build_sweep_tables(const JointModel& model, const Fragment& fragment,
                               const MechanicsParams& params) {
  mechanics::check_params(params);
  const JointSurface& s = model.surface;
  const std::size_t n = s.size();
  SweepTables t;
  t.center = fragment.cut.center_mm;
  t.kn_h = detail::normal_modulus_mpa(params.youngs_modulus_mpa, params.poisson_ratio);
  t.ks_h = params.springs == SpringModel::kawai
               ? detail::shear_modulus_mpa(params.youngs_modulus_mpa, params.poisson_ratio)
               : 0.0;
  // Circumcentres as in the direct path's element table.
  JointModel about_o = model;
  about_o.pelvis_reference_mm = t.center;
  MechanicsParams unit = params;
  unit.constant_thickness_mm = 1.0;
  const mechanics::ElementTable et = mechanics::build_element_table(about_o, unit);
  t.k_hat.resize(static_cast<Eigen::Index>(n), 21);
  t.k_check.setZero(static_cast<Eigen::Index>(n), 21);
  t.b_normal.resize(static_cast<Eigen::Index>(n), 6);
  t.centroid_offset = et.centroid_offset;
  t.check_offset = et.check_offset;
  t.normal = s.normal;
  t.area_mm2 = s.area_mm2;
  t.moves.assign(n, 1);
  t.thickness_mm = s.thickness_mm;
  t.radial0_mm.resize(n);
  t.facing0.resize(n);
  for (std::size_t e = 0; e < n; ++e) {
    const Eigen::Vector3d c = s.centroid(e);
    t.radial0_mm[e] = (c - model.head_center_mm).norm();
    t.facing0[e] = s.normal[e].dot((model.head_center_mm - c).normalized());
  }

  for (std::size_t e = 0; e < n; ++e) {
    const auto row = static_cast<Eigen::Index>(e);
    for (int i = 0; i < 21; ++i) t.k_hat(row, i) = et.stiffness[e][static_cast<std::size_t>(i)];
    detail::add_point_stiffness(v3(et.check_offset[e]), v3(s.normal[e]), t.kn_h, t.ks_h,
                                s.area_mm2[e], t.k_check.row(row).data());
    const Eigen::Vector3d rn = et.centroid_offset[e].cross(s.normal[e]);
    t.b_normal.row(row) << s.normal[e].x(), s.normal[e].y(), s.normal[e].z(), rn.x(), rn.y(), rn.z();
    if (!fragment.triangle_moves.empty()) t.moves[e] = fragment.triangle_moves[e];
  }
  return t;
}

void solve_poses_batched(const JointModel& model, const SweepTables& t,
                         const MechanicsParams& p, const JointSurfaceConfig& config,
                         const std::vector<Pose>& poses, std::vector<PoseOutcome>& outcomes,
                         float* fields) {
  const std::size_t n = t.area_mm2.size();
  const auto np = static_cast<Eigen::Index>(poses.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  outcomes.assign(poses.size(), PoseOutcome{});
  // Weights of every (pose, triangle): 1/h for springs that face the head, else 0; split into
  // moving and fixed triangles (fixed ones are not carried by T).
  const bool any_fixed = std::find(t.moves.begin(), t.moves.end(), 0) != t.moves.end();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> w_move =
      Eigen::MatrixXd::Zero(np, static_cast<Eigen::Index>(n));
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> w_fix;
  if (any_fixed) w_fix = Eigen::MatrixXd::Zero(np, static_cast<Eigen::Index>(n));
  std::vector<Eigen::Matrix3d> rot(poses.size());
  const double cos_max = std::cos(deg_to_rad(config.max_normal_angle_deg));
  for (Eigen::Index q = 0; q < np; ++q) {
    const Pose& pose = poses[static_cast<std::size_t>(q)];
    rot[static_cast<std::size_t>(q)] = pose_rotation(pose);
    const Eigen::Matrix3d& r = rot[static_cast<std::size_t>(q)];
    for (std::size_t e = 0; e < n; ++e) {
      const bool mv = t.moves[e];
      const Eigen::Vector3d c = mv ? Eigen::Vector3d(t.center + r * t.centroid_offset[e] + pose.translation_mm)
                                   : Eigen::Vector3d(t.center + t.centroid_offset[e]);
      const Eigen::Vector3d nn = mv ? Eigen::Vector3d(r * t.normal[e]) : t.normal[e];
      // As posed_model (moved_thickness, still_faces_head), with the unmoved terms precomputed.
      const Eigen::Vector3d to_head = model.head_center_mm - c;
      const double radial = to_head.norm();
      const double measured = t.thickness_mm.empty() ? radial - model.head_radius_mm
                                                     : t.thickness_mm[e] + (radial - t.radial0_mm[e]);
      if (!(measured > 0.0) || measured > config.max_gap_mm) continue;
      if (nn.dot(to_head.normalized()) < std::min(cos_max, t.facing0[e] - 1e-12)) continue;
      const double h = p.constant_thickness_mm ? *p.constant_thickness_mm
                                               : std::max(measured, p.min_thickness_mm);
      (mv ? w_move : w_fix)(q, static_cast<Eigen::Index>(e)) = 1.0 / h;
    }
  }
  // The assembly of all poses of the chunk: two products each for K and the check matrix.
  const SweepTables::Rows21 s_move = w_move * t.k_hat, c_move = w_move * t.k_check;
  SweepTables::Rows21 s_fix, c_fix;
  if (any_fixed) {
    s_fix = w_fix * t.k_hat;
    c_fix = w_fix * t.k_check;
  }
  const int ndof = p.dofs == PelvisDofs::all ? 6 : 3;
  constexpr double kAmbiguousFraction = 1e-3;  // as in solve_contact

  std::vector<double> w(n), delta(n, 0.0);
  std::vector<std::uint8_t> active(n), next(n);
  for (Eigen::Index q = 0; q < np; ++q) {
    PoseOutcome& out = outcomes[static_cast<std::size_t>(q)];
    out.peak_pressure_mpa = out.mean_pressure_mpa = out.contact_area_mm2 = nan;
    const Eigen::Matrix3d& r = rot[static_cast<std::size_t>(q)];
    const Pose& pose = poses[static_cast<std::size_t>(q)];
    std::size_t candidates = 0;
    for (std::size_t e = 0; e < n; ++e) {
      w[e] = t.moves[e] ? w_move(q, static_cast<Eigen::Index>(e)) : w_fix(q, static_cast<Eigen::Index>(e));
      active[e] = w[e] > 0;
      candidates += active[e];
    }
    if (candidates == 0) {
      out.status = SolveStatus::no_springs;
      continue;
    }
    // Packed sums in the unrotated frame, updated by differences as springs change state.
    Eigen::Matrix<double, 1, 21> sm = s_move.row(q), cm = c_move.row(q), sf, cf;
    if (any_fixed) {
      sf = s_fix.row(q);
      cf = c_fix.row(q);
    } else {
      sf.setZero();
      cf.setZero();
    }
    double area = 0, second = 0;
    Eigen::Vector3d first = Eigen::Vector3d::Zero();
    for (std::size_t e = 0; e < n; ++e)
      if (active[e]) {
        // Moments of the moved circumcentres. The ratio only needs their spread, which a rigid
        // motion of all of them leaves unchanged, so rotate only when some triangles stay.
        const Eigen::Vector3d rc = (any_fixed && t.moves[e]) ? Eigen::Vector3d(r * t.check_offset[e]) : t.check_offset[e];
        area += t.area_mm2[e];
        first += t.area_mm2[e] * rc;
        second += t.area_mm2[e] * rc.squaredNorm();
      }
    const Eigen::Vector3d o = t.center + pose.translation_mm;
    Vec6 load;
    load.head<3>() = p.force_n;
    load.tail<3>() = (p.force_point_mm - o).cross(p.force_n);
    std::unordered_set<std::vector<std::uint8_t>, SetHash> seen;
    Vec6 u = Vec6::Zero(), v = Vec6::Zero();
    bool converged = false, single = false;
    SolveStatus status = SolveStatus::ok;
    int it = 0;
    for (it = 1; it <= p.max_iterations; ++it) {
      seen.insert(active);
      const Mat6 kc = rotate(unpack(cm.data()), r) + unpack(cf.data());
      double kc_full[36];
      Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> kc_map(kc_full);
      kc_map = kc;
      if (mechanics::stiffness_ratio_from(kc_full, area, first, second, p.dofs) < p.zero_mode_ratio) {
        status = SolveStatus::zero_stiffness_mode;
        break;
      }
      const Mat6 k = rotate(unpack(sm.data()), r) + unpack(sf.data());
      double a[36];
      for (int i = 0; i < ndof; ++i)
        for (int j = 0; j < ndof; ++j) a[i * ndof + j] = k(i, j);
      if (!detail::cholesky_factor(a, ndof)) {
        status = SolveStatus::singular;
        break;
      }
      double b[6];
      for (int i = 0; i < ndof; ++i) b[i] = load[i];
      detail::cholesky_solve(a, ndof, b);
      u.setZero();
      for (int i = 0; i < ndof; ++i) u[i] = b[i];
      v.head<3>() = r.transpose() * u.head<3>();
      v.tail<3>() = r.transpose() * u.tail<3>();
      double scale = 0;
      for (std::size_t e = 0; e < n; ++e) {
        if (w[e] <= 0) continue;
        const auto row = t.b_normal.row(static_cast<Eigen::Index>(e));
        delta[e] = t.moves[e] ? row.dot(v.transpose()) : row.dot(u.transpose());
        scale = std::max(scale, std::abs(delta[e]));
      }
      const double eps = std::max(p.contact_tolerance, 1e-12) * scale;
      std::size_t n_active = 0;
      for (std::size_t e = 0; e < n; ++e) {
        next[e] = w[e] > 0 && (active[e] ? delta[e] >= -eps : delta[e] > eps);
        n_active += next[e];
      }
      if (single && next != active) {
        std::size_t worst = n;
        double worst_v = -1;
        for (std::size_t e = 0; e < n; ++e)
          if (next[e] != active[e] && std::abs(delta[e]) > worst_v) {
            worst_v = std::abs(delta[e]);
            worst = e;
          }
        next = active;
        if (worst < n) next[worst] = !active[worst];
        n_active = static_cast<std::size_t>(std::count(next.begin(), next.end(), 1));
      }
      if (n_active == 0) {
        status = SolveStatus::no_contact;
        break;
      }
      if (next == active) {
        converged = true;
        break;
      }
      if (seen.count(next)) {
        double worst = 0;
        std::size_t changes = 0;
        for (std::size_t e = 0; e < n; ++e)
          if (next[e] != active[e]) {
            worst = std::max(worst, std::abs(delta[e]));
            ++changes;
          }
        if (worst <= kAmbiguousFraction * scale) {
          out.ambiguous_springs = static_cast<std::int32_t>(changes);
          converged = true;
          break;
        }
        if (single) {
          status = SolveStatus::cycling;
          break;
        }
        single = true;
        seen.clear();
        seen.insert(active);
        std::size_t worst_e = n;
        double worst_v = -1;
        for (std::size_t e = 0; e < n; ++e)
          if (next[e] != active[e] && std::abs(delta[e]) > worst_v) {
            worst_v = std::abs(delta[e]);
            worst_e = e;
          }
        next = active;
        if (worst_e < n) next[worst_e] = !active[worst_e];
      }
      // Update the sums by the springs that changed (the seed's subtract-K_e update).
      for (std::size_t e = 0; e < n; ++e) {
        if (next[e] == active[e]) continue;
        const double sign = next[e] ? 1.0 : -1.0;
        const auto row = static_cast<Eigen::Index>(e);
        if (t.moves[e]) {
          sm += sign * w[e] * t.k_hat.row(row);
          cm += sign * w[e] * t.k_check.row(row);
        } else {
          sf += sign * w[e] * t.k_hat.row(row);
          cf += sign * w[e] * t.k_check.row(row);
        }
        const Eigen::Vector3d rc = (any_fixed && t.moves[e]) ? Eigen::Vector3d(r * t.check_offset[e]) : t.check_offset[e];
        area += sign * t.area_mm2[e];
        first += sign * t.area_mm2[e] * rc;
        second += sign * t.area_mm2[e] * rc.squaredNorm();
      }
      active.swap(next);
    }
    out.iterations = std::min(it, p.max_iterations);
    if (status == SolveStatus::ok && !converged) status = SolveStatus::not_converged;
    out.status = status;
    if (status != SolveStatus::ok) continue;
    double peak = 0, weighted = 0, contact = 0;
    for (std::size_t e = 0; e < n; ++e) {
      float pe = 0.0f;
      if (active[e]) {
        const double pr = t.kn_h * w[e] * delta[e];
        peak = std::max(peak, pr);
        weighted += pr * t.area_mm2[e];
        contact += t.area_mm2[e];
        pe = static_cast<float>(pr);
      }
      if (fields) fields[static_cast<std::size_t>(q) * n + e] = pe;
    }
    out.peak_pressure_mpa = peak;
    out.mean_pressure_mpa = contact > 0 ? weighted / contact : 0.0;
    out.contact_area_mm2 = contact;
  }
}

}  // namespace coxa
