#include "cohort/patient_result.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>

#include "cohort/csv.hpp"
#include "coxa/error.hpp"

namespace coxa::cohort {

namespace {

std::string num(double v) { return std::isfinite(v) ? fmt::format("{}", v) : std::string(); }

double parse_num(const std::string& s) {
  if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') throw ConfigError("not a number: '" + s + "'");
  return v;
}

// One column: its name, how to write it and how to read it back.
struct Column {
  const char* name;
  std::function<std::string(const PatientResult&)> get;
  std::function<void(PatientResult&, const std::string&)> set;
};

#define COXA_NUM_COLUMN(field) \
  Column { #field, [](const PatientResult& r) { return num(r.field); }, \
           [](PatientResult& r, const std::string& s) { r.field = parse_num(s); } }
#define COXA_INT_COLUMN(field) \
  Column { #field, [](const PatientResult& r) { return fmt::format("{}", r.field); }, \
           [](PatientResult& r, const std::string& s) { r.field = std::atoll(s.c_str()); } }
#define COXA_STR_COLUMN(field) \
  Column { #field, [](const PatientResult& r) { return r.field; }, \
           [](PatientResult& r, const std::string& s) { r.field = s; } }

const std::vector<Column>& columns() {
  static const std::vector<Column> all = {
      COXA_STR_COLUMN(patient_id),
      Column{"status", [](const PatientResult& r) { return std::string(r.ok ? "ok" : "failed"); },
             [](PatientResult& r, const std::string& s) {
               if (s != "ok" && s != "failed") throw ConfigError("status '" + s + "'");
               r.ok = s == "ok";
             }},
      COXA_STR_COLUMN(error),
      COXA_INT_COLUMN(error_code),
      COXA_STR_COLUMN(side),
      COXA_NUM_COLUMN(body_mass_kg),
      COXA_NUM_COLUMN(lce_deg_before),
      COXA_NUM_COLUMN(lce_deg_after),
      COXA_NUM_COLUMN(ace_deg_before),
      COXA_NUM_COLUMN(ace_deg_after),
      COXA_NUM_COLUMN(head_coverage_pct_before),
      COXA_NUM_COLUMN(head_coverage_pct_after),
      COXA_NUM_COLUMN(baseline_peak_mpa),
      COXA_NUM_COLUMN(optimal_peak_mpa),
      COXA_NUM_COLUMN(reduction_pct),
      COXA_NUM_COLUMN(optimal_anterior_deg),
      COXA_NUM_COLUMN(optimal_lateral_deg),
      COXA_INT_COLUMN(poses),
      COXA_INT_COLUMN(failed_poses),
      COXA_STR_COLUMN(backend),
      COXA_NUM_COLUMN(prepare_seconds),
      COXA_NUM_COLUMN(sweep_seconds),
      COXA_NUM_COLUMN(total_seconds),
      COXA_STR_COLUMN(inputs_key),  // last: only in status.csv and MPI messages
  };
  return all;
}

#undef COXA_NUM_COLUMN
#undef COXA_INT_COLUMN
#undef COXA_STR_COLUMN

}  // namespace

PatientResult empty_result(const std::string& patient_id) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PatientResult r;
  r.patient_id = patient_id;
  r.body_mass_kg = r.lce_deg_before = r.lce_deg_after = r.ace_deg_before = r.ace_deg_after = nan;
  r.head_coverage_pct_before = r.head_coverage_pct_after = nan;
  r.baseline_peak_mpa = r.optimal_peak_mpa = r.reduction_pct = nan;
  r.optimal_anterior_deg = r.optimal_lateral_deg = nan;
  r.prepare_seconds = r.sweep_seconds = r.total_seconds = nan;
  return r;
}

std::vector<std::string> result_columns(bool with_key) {
  std::vector<std::string> names;
  for (const auto& c : columns()) names.push_back(c.name);
  if (!with_key) names.pop_back();
  return names;
}

bool is_timing_column(const std::string& name) {
  return name.size() > 8 && name.compare(name.size() - 8, 8, "_seconds") == 0;
}

std::vector<std::string> result_fields(const PatientResult& r, bool with_key) {
  std::vector<std::string> fields;
  for (const auto& c : columns()) fields.push_back(c.get(r));
  if (!with_key) fields.pop_back();
  return fields;
}

std::string encode_result(const PatientResult& r, bool with_key) {
  return csv_record(result_fields(r, with_key));
}

PatientResult decode_result(const std::vector<std::string>& names, const std::string& record) {
  const std::vector<std::string> fields = split_csv_record(record, "result record");
  if (fields.size() != names.size())
    throw ConfigError(fmt::format("result record: {} fields for {} columns", fields.size(),
                                  names.size()));
  PatientResult r = empty_result("");
  std::size_t matched = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (const auto& c : columns()) {
      if (names[i] != c.name) continue;
      try {
        c.set(r, fields[i]);
      } catch (const ConfigError& e) {
        throw ConfigError(fmt::format("result record, column {}: {}", c.name, e.what()));
      }
      ++matched;
    }
  }
  if (matched != names.size()) throw ConfigError("result record: unknown column");
  return r;
}

}  // namespace coxa::cohort
