#include "pipeline/analysis.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"

namespace coxa::pipeline {

AnalysisRun analyze_model(const JointModel& model, const Config& config,
                          const std::filesystem::path& out, const std::string& command) {
  AnalysisRun run;
  run.load = resolve_load(config.load, model);
  const MechanicsParams params = mechanics_params(config, model);
  const auto t0 = std::chrono::steady_clock::now();
  run.result = solve_contact(model, params);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  h5::AtomicPath target(out);
  {
    h5::File file = h5::File::create(target.temp());
    write_provenance(file, FileProvenance{to_toml(config), "cpu", "cpu", command});
    write_model(file, model);
    write_analysis(file, run.result, run.load, 0.0, 0.0);
    file.close();
  }
  target.commit();
  return run;
}

JsonObject analysis_json(const AnalysisRun& run) {
  const ContactResult& r = run.result;
  JsonObject load;
  load.str("preset", run.load.preset)
      .num("magnitude_n", run.load.magnitude_n)
      .array("direction", {run.load.direction.x(), run.load.direction.y(), run.load.direction.z()})
      .str("convention", "force applied to the pelvis, hip frame (lateral, anterior, superior)")
      .str("point", run.load.point_description);
  JsonObject j;
  j.str("status", to_string(r.status))
      .num("peak_pressure_mpa", r.peak_pressure_mpa)
      .num("mean_pressure_mpa", r.mean_pressure_mpa)
      .num("contact_area_mm2", r.contact_area_mm2)
      .null("lce_deg")  // coverage needs the bones (CT path); meshes alone do not give it
      .array("contact_force_n", {r.contact_force_n.x(), r.contact_force_n.y(), r.contact_force_n.z()})
      .num("equilibrium_residual", r.equilibrium_residual)
      .integer("iterations", r.iterations)
      .num("seconds", run.seconds)
      .str("backend", "cpu")
      .object("load", load);
  if (!r.message.empty()) j.str("message", r.message);
  return j;
}

void log_analysis(const AnalysisRun& run) {
  const ContactResult& r = run.result;
  spdlog::info("load: {} preset, {:.1f} N applied to the pelvis along ({:.3f}, {:.3f}, {:.3f}) "
               "(lateral, anterior, superior), through the {}",
               run.load.preset, run.load.magnitude_n, run.load.direction.x(),
               run.load.direction.y(), run.load.direction.z(), run.load.point_description);
  if (r.status != SolveStatus::ok) {
    spdlog::error("no answer: {} ({})", to_string(r.status), r.message);
    return;
  }
  spdlog::info("peak pressure {:.3f} MPa, mean {:.3f} MPa, contact area {:.1f} mm^2, "
               "{} active-set passes, equilibrium residual {:.1e}, {:.3f} s",
               r.peak_pressure_mpa, r.mean_pressure_mpa, r.contact_area_mm2, r.iterations,
               r.equilibrium_residual, run.seconds);
}

}  // namespace coxa::pipeline
