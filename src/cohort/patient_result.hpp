// One row of the cohort summary: what became of one patient. The same text encoding (a CSV
// record under a fixed header) is used for the summary, for each patient's status.csv (the
// completion marker --resume reads back) and for results sent between MPI ranks, so a row
// survives every trip bit for bit (numbers are written in their shortest exact form).
#pragma once
#include <string>
#include <vector>

namespace coxa::cohort {

struct PatientResult {
  std::string patient_id;
  bool ok = false;
  std::string error;        // "" when ok; else "stage: message" (no CT path, no patient name)
  int error_code = 0;       // the exit code class of the failure (2 config, 3 input, 4, 1)
  std::string side;
  double body_mass_kg = 0;  // NaN when the row's value was unusable
  double lce_deg_before = 0, lce_deg_after = 0;
  double ace_deg_before = 0, ace_deg_after = 0;
  double head_coverage_pct_before = 0, head_coverage_pct_after = 0;
  double baseline_peak_mpa = 0, optimal_peak_mpa = 0, reduction_pct = 0;
  double optimal_anterior_deg = 0, optimal_lateral_deg = 0;
  long long poses = 0, failed_poses = 0;
  std::string backend;
  double prepare_seconds = 0, sweep_seconds = 0, total_seconds = 0;
  std::string inputs_key;   // fingerprint of the row's inputs (resume); not in the summary
  bool skipped = false;     // --resume found it complete (progress display only; not encoded)
};

// A result with every number NaN: the starting point of each patient.
PatientResult empty_result(const std::string& patient_id);

// The summary's column names, in order (inputs_key excluded unless with_key).
std::vector<std::string> result_columns(bool with_key = false);
// The timing columns, which differ between otherwise identical runs.
bool is_timing_column(const std::string& name);

std::vector<std::string> result_fields(const PatientResult& r, bool with_key = false);
std::string encode_result(const PatientResult& r, bool with_key = true);  // one CSV record
// Parses a record written by encode_result under `columns`; ConfigError if malformed.
PatientResult decode_result(const std::vector<std::string>& columns, const std::string& record);

}  // namespace coxa::cohort
