#include "pipeline/cohort_patient.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/analysis.hpp"
#include "pipeline/prepare_ct.hpp"
#include "pipeline/sweep_case.hpp"
#include "cohort/patient_folder.hpp"
#include "cohort/patient_log.hpp"
#include "io/atomic_path.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "coxa/model_types.hpp"
#include "io/model_file.hpp"
#include "io/sweep_file.hpp"

namespace coxa::pipeline {

namespace fs = std::filesystem;
using cohort::PatientResult;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

std::string clean_reason(std::string text, const fs::path& ct) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  const std::string path = ct.string();
  if (path.empty()) return text;
  for (auto pos = text.find(path); pos != std::string::npos; pos = text.find(path, pos + 4))
    text.replace(pos, path.size(), "<ct>");
  return text;
}

namespace {

// The row's config: the cohort's --config and --set, then body_mass_kg, then its own columns.
Config row_config(const cohort::ManifestRow& row, const CohortContext& ctx,
                  std::vector<std::string>& overrides) {
  overrides = ctx.overrides;
  if (row.body_mass_kg.empty()) throw ConfigError("body_mass_kg is empty");
  overrides.push_back("load.body_mass_kg=" + row.body_mass_kg);
  overrides.insert(overrides.end(), row.overrides.begin(), row.overrides.end());
  std::optional<fs::path> file;
  if (!ctx.config_file.empty()) file = ctx.config_file;
  try {
    return load_config(file, overrides);
  } catch (const ConfigError& e) {
    // Why: the row's values reach load_config as overrides; say where they came from.
    throw ConfigError(fmt::format("manifest line {} (body_mass_kg and section.key columns "
                                  "applied as overrides): {}",
                                  row.line, e.what()));
  }
}

// Fills the result from the sweep (coverage before = the sweep's own measure of the unmoved
// pose, so before and after are measured alike; after = at the optimum).
void fill_from_sweep(PatientResult& r, const SweepCaseResult& s, const fs::path& sweep_h5) {
  const bool measured = std::isfinite(s.baseline_coverage.lce_deg);
  const Coverage& before = measured ? s.baseline_coverage : s.model_coverage;
  r.lce_deg_before = before.lce_deg;
  r.ace_deg_before = before.ace_deg;
  r.head_coverage_pct_before = before.head_coverage_pct;
  r.baseline_peak_mpa =
      s.baseline.status == SolveStatus::ok ? s.baseline.peak_pressure_mpa : std::nan("");
  r.poses = static_cast<long long>(s.poses);
  r.failed_poses = static_cast<long long>(s.failed_poses);
  r.backend = s.backend;
  if (!s.optimum.found) throw NoAnswerError("no pose of the grid gave an answer within the constraints");
  r.optimal_peak_mpa = s.optimum.peak_pressure_mpa;
  r.optimal_anterior_deg = s.optimum.anterior_deg;
  r.optimal_lateral_deg = s.optimum.lateral_deg;
  r.reduction_pct = s.reduction_pct;
  const h5::File f = h5::File::open_read(sweep_h5);
  r.lce_deg_after = read_sweep_value(f, "lce_deg", s.optimum.index);
  r.ace_deg_after = read_sweep_value(f, "ace_deg", s.optimum.index);
  r.head_coverage_pct_after = read_sweep_value(f, "head_coverage_pct", s.optimum.index);
}

}  // namespace

PatientResult run_cohort_patient(const cohort::ManifestRow& row, const CohortContext& ctx) {
  const auto t0 = Clock::now();
  PatientResult r = cohort::empty_result(row.patient_id);
  r.side = row.side;
  const fs::path final_folder = ctx.out_dir / row.patient_id;

  // The row's config first: --resume compares the fingerprint of the resolved inputs. A bad
  // value fails this patient only; its reason is recorded below, inside the patient's log.
  std::vector<std::string> overrides;
  std::optional<Config> config;
  std::exception_ptr config_failure;
  try {
    r.body_mass_kg = std::stod(row.body_mass_kg);
  } catch (const std::exception&) {
  }
  try {
    config = row_config(row, ctx, overrides);
    r.body_mass_kg = config->load.body_mass_kg;
    side_from_string(row.side);
    r.inputs_key = cohort::fingerprint(row.ct.string() + "\n" + row.side + "\n" +
                                       to_toml(*config) + "\n" + ctx.backend);
  } catch (const Error&) {
    config_failure = std::current_exception();
  }
  if (ctx.resume && !config_failure) {
    if (auto done = cohort::completed_result(final_folder, row.patient_id, r.inputs_key)) {
      done->skipped = true;  // the progress line says so
      return *done;
    }
  }

  AtomicPath folder(final_folder);
  fs::create_directories(folder.temp());
  std::string stage = "config";
  {
    cohort::PatientLogScope log(folder.temp() / "patient.log");
    try {
      if (config_failure) std::rethrow_exception(config_failure);
      spdlog::info("patient {}: side {}, body mass {} kg", row.patient_id, row.side,
                   config->load.body_mass_kg);
      stage = "prepare";
      if (row.ct.empty()) throw InputError("the manifest names no CT");
      if (!fs::exists(row.ct)) throw InputError("the CT file or folder does not exist");
      const fs::path model_path = folder.temp() / "model.h5";
      CtPrepareRequest prepare{row.ct.string(), "", row.side, model_path.string()};
      prepare.threads = ctx.threads;
      prepare_ct(prepare, *config);
      if (ctx.prepared) ctx.prepared();  // the CT and its labels are out of memory now
      r.prepare_seconds = since(t0);

      stage = "analysis";
      JointModel model;
      {
        const h5::File in = h5::File::open_read(model_path);
        model = read_model(in);
      }
      log_analysis(analyze_model(model, *config, folder.temp() / "result.h5", "cohort"));

      stage = "sweep";
      const auto t_sweep = Clock::now();
      SweepCaseRequest rq;
      rq.model_path = model_path.string();
      rq.out_path = (folder.temp() / "sweep.h5").string();
      rq.config = *config;
      rq.backend = ctx.backend;
      rq.threads = ctx.threads;
      rq.progress = ProgressStyle::none;
      rq.command = "cohort";
      const SweepCaseResult s = run_sweep_case(rq);
      r.sweep_seconds = since(t_sweep);
      fill_from_sweep(r, s, rq.out_path);
      r.ok = true;
      spdlog::info("patient {} done: LCE {:.1f} -> {:.1f} deg, peak {:.3f} -> {:.3f} MPa at "
                   "anterior {} deg, lateral {} deg",
                   row.patient_id, r.lce_deg_before, r.lce_deg_after, r.baseline_peak_mpa,
                   r.optimal_peak_mpa, r.optimal_anterior_deg, r.optimal_lateral_deg);
    } catch (const Error& e) {
      r.ok = false;
      r.error = stage + ": " + clean_reason(e.what(), row.ct);
      r.error_code = static_cast<int>(e.exit_code());
    } catch (const std::exception& e) {
      r.ok = false;
      r.error = stage + ": internal error: " + clean_reason(e.what(), row.ct);
      r.error_code = static_cast<int>(ExitCode::internal);
    }
    if (!r.ok) spdlog::error("patient {} failed: {}", row.patient_id, r.error);
  }
  r.total_seconds = since(t0);
  cohort::write_status(folder.temp(), r);
  std::error_code ec;
  fs::remove_all(final_folder, ec);  // the previous run's folder (failed, partial or stale)
  folder.commit();
  return r;
}

}  // namespace coxa::pipeline
