// The CPU sweep: poses in chunks (bounded memory), each chunk spread over all cores, results
// handed to the consumer in pose order. Per pose: move the fragment, re-measure thickness,
// solve and prune (the shared per-pose code of solve_contact).
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "coxa/error.hpp"
#include "coxa/sweep.hpp"
#include "coxa/sweep_tables.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa {

std::vector<double> grid_values(const GridRange& r) {
  if (!(r.step_deg > 0) || !(r.stop_deg >= r.start_deg))
    throw ConfigError(fmt::format("grid {}:{}:{} deg; expected start <= stop and step > 0",
                                  r.start_deg, r.stop_deg, r.step_deg));
  std::vector<double> v;
  const auto n = static_cast<std::int64_t>(std::floor((r.stop_deg - r.start_deg) / r.step_deg + 1e-9));
  for (std::int64_t i = 0; i <= n; ++i) v.push_back(r.start_deg + static_cast<double>(i) * r.step_deg);
  return v;
}

ContactResult solve_pose_direct(const JointModel& model, const Fragment& fragment,
                                const MechanicsParams& params, const JointSurfaceConfig& config,
                                const Pose& pose, std::vector<std::uint8_t>* kept) {
  std::vector<std::uint8_t> local;
  std::vector<std::uint8_t>& k = kept ? *kept : local;
  const JointModel posed = posed_model(model, fragment, pose, config, &k);
  ContactResult r = solve_contact(posed, params);
  // Per-triangle arrays back on the original triangles (dropped ones carry zeros).
  auto expand = [&](std::vector<double>& values) {
    std::vector<double> full(model.surface.size(), 0.0);
    std::size_t j = 0;
    for (std::size_t e = 0; e < full.size(); ++e)
      if (k[e]) full[e] = values.empty() ? 0.0 : values[j++];
    values.swap(full);
  };
  expand(r.pressure_mpa);
  expand(r.shear_x_mpa);
  expand(r.shear_y_mpa);
  std::vector<std::uint8_t> active(model.surface.size(), 0);
  std::size_t j = 0;
  for (std::size_t e = 0; e < active.size(); ++e)
    if (k[e]) active[e] = r.active.empty() ? 0 : r.active[j++];
  r.active.swap(active);
  return r;
}

std::string run_sweep_cpu(const SweepRequest& req, const ChunkConsumer& consume,
                          const ProgressCallback& progress) {
  if (!req.model) throw ConfigError("sweep: no model");
  const std::size_t na = req.anterior_deg.size(), nl = req.lateral_deg.size();
  const std::size_t total = na * nl;
  const std::size_t m = req.model->surface.size();
  const std::size_t chunk = std::max<std::size_t>(1, req.chunk_poses);
  const int threads = sweep::resolve_threads(req.threads);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (req.formulation != "batched" && req.formulation != "fused" && req.formulation != "direct")
    throw ConfigError(fmt::format("sweep formulation '{}'; expected batched, fused or direct",
                                  req.formulation));
  const bool batched = req.formulation != "direct";
  const CpuAssembly assembly = req.formulation == "fused" ? CpuAssembly::fused : CpuAssembly::batched;
  SweepTables tables;
  if (batched) tables = build_sweep_tables(*req.model, req.fragment, req.params, req.joint_surface);
  constexpr std::size_t kBatch = 32;  // poses per product: amortises reading the tables
  for (std::size_t first = 0; first < total; first += chunk) {
    SweepChunk out;
    out.first_pose = first;
    const std::size_t count = std::min(chunk, total - first);
    out.outcomes.resize(count);
    if (req.fields) out.pressure_mpa.assign(count * m, 0.0f);
    auto pose_of = [&](std::size_t flat) {
      Pose pose;
      pose.anterior_deg = req.anterior_deg[flat / nl];
      pose.lateral_deg = req.lateral_deg[flat % nl];
      return pose;
    };
    if (batched) {
      const std::size_t batches = (count + kBatch - 1) / kBatch;
      sweep::parallel_for(batches, threads, [&](std::size_t b) {
        const std::size_t lo = b * kBatch, hi = std::min(count, lo + kBatch);
        std::vector<Pose> poses;
        for (std::size_t i = lo; i < hi; ++i) poses.push_back(pose_of(first + i));
        std::vector<PoseOutcome> outcomes;
        solve_poses_cpu(tables, assembly, poses, outcomes,
                        req.fields ? out.pressure_mpa.data() + lo * m : nullptr);
        for (std::size_t i = lo; i < hi; ++i) {
          out.outcomes[i] = outcomes[i - lo];
          out.outcomes[i].coverage =
              req.coverage ? req.coverage(poses[i - lo]) : Coverage{nan, nan, nan, nan};
        }
      });
      consume(out);
      if (progress) progress(first + count, total);
      continue;
    }
    sweep::parallel_for(count, threads, [&](std::size_t i) {
      const std::size_t flat = first + i;
      Pose pose;
      pose.anterior_deg = req.anterior_deg[flat / nl];
      pose.lateral_deg = req.lateral_deg[flat % nl];
      PoseOutcome& o = out.outcomes[i];
      try {
        const ContactResult r =
            solve_pose_direct(*req.model, req.fragment, req.params, req.joint_surface, pose);
        o.status = r.status;
        o.iterations = r.iterations;
        o.peak_pressure_mpa = r.status == SolveStatus::ok ? r.peak_pressure_mpa : nan;
        o.mean_pressure_mpa = r.status == SolveStatus::ok ? r.mean_pressure_mpa : nan;
        o.contact_area_mm2 = r.status == SolveStatus::ok ? r.contact_area_mm2 : nan;
        o.ambiguous_springs = r.ambiguous_springs;
        if (req.fields && r.status == SolveStatus::ok)
          for (std::size_t e = 0; e < m; ++e)
            out.pressure_mpa[i * m + e] = static_cast<float>(r.pressure_mpa[e]);
      } catch (const std::exception&) {
        // One bad pose never stops a sweep: it is recorded as a failed solve.
        o.status = SolveStatus::singular;
        o.peak_pressure_mpa = o.mean_pressure_mpa = o.contact_area_mm2 = nan;
      }
      o.coverage = req.coverage ? req.coverage(pose) : Coverage{nan, nan, nan, nan};
    });
    consume(out);
    if (progress) progress(first + count, total);
  }
  return fmt::format("cpu ({} threads)", threads);
}

}  // namespace coxa
