#include "cohort/summary_file.hpp"

#include <fmt/format.h>

#include <fstream>
#include <limits>
#include <map>

#include "cohort/csv.hpp"
#include "io/atomic_path.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"

namespace coxa::cohort {

namespace {

// Units of the numeric columns ("" marks a text column, "count" an integer one).
std::string column_units(const std::string& name) {
  static const std::map<std::string, std::string> units = {
      {"patient_id", ""}, {"error", ""}, {"side", ""}, {"backend", ""},
      {"status", "count"}, {"error_code", "count"}, {"poses", "count"}, {"failed_poses", "count"},
      {"body_mass_kg", "kg"}, {"lce_deg_before", "deg"}, {"lce_deg_after", "deg"},
      {"ace_deg_before", "deg"}, {"ace_deg_after", "deg"},
      {"head_coverage_pct_before", "%"}, {"head_coverage_pct_after", "%"},
      {"baseline_peak_mpa", "MPa"}, {"optimal_peak_mpa", "MPa"}, {"reduction_pct", "%"},
      {"optimal_anterior_deg", "deg"}, {"optimal_lateral_deg", "deg"},
      {"prepare_seconds", "s"}, {"sweep_seconds", "s"}, {"total_seconds", "s"}};
  const auto it = units.find(name);
  if (it == units.end()) throw IoError("summary column '" + name + "' has no unit");
  return it->second;
}

void write_csv(const std::filesystem::path& path, const std::vector<PatientResult>& rows) {
  AtomicPath target(path);
  {
    std::ofstream out(target.temp(), std::ios::binary);
    out << csv_record(result_columns()) << '\n';
    for (const auto& r : rows) out << encode_result(r, false) << '\n';
    out.flush();
    if (!out) throw IoError("cannot write the cohort summary " + target.temp().string());
  }
  target.commit();
}

void write_h5(const std::filesystem::path& path, const std::vector<PatientResult>& rows,
              const std::string& config_toml, const std::string& backend) {
  AtomicPath target(path);
  {
    h5::File file = h5::File::create(target.temp());
    write_provenance(file, FileProvenance{config_toml, backend, backend, "cohort"});
    const std::vector<std::string> names = result_columns();
    const h5::hsize n = rows.size();
    file.create_group("/cohort");
    file.set_attr("/cohort", "patients", static_cast<std::int64_t>(n));
    for (std::size_t c = 0; c < names.size(); ++c) {
      const std::string& name = names[c];
      const std::string units = column_units(name);
      const std::string path_in = "/cohort/" + name;
      std::vector<std::string> text;
      for (const auto& r : rows) text.push_back(result_fields(r)[c]);
      if (name == "status") {
        std::vector<std::int32_t> codes;
        for (const auto& r : rows) codes.push_back(r.ok ? 0 : 1);
        file.write(path_in, codes, {n}, "");
        file.set_attr(path_in, "names", std::string("0:ok,1:failed"));
      } else if (units.empty()) {
        file.write_strings(path_in, text);
      } else if (units == "count") {
        std::vector<std::int32_t> v;
        for (const auto& t : text) v.push_back(static_cast<std::int32_t>(std::stoll(t)));
        file.write(path_in, v, {n}, "1");
      } else {
        std::vector<double> v;
        for (const auto& t : text)
          v.push_back(t.empty() ? std::numeric_limits<double>::quiet_NaN() : std::stod(t));
        file.write(path_in, v, {n}, units);
      }
    }
    file.close();
  }
  target.commit();
}

}  // namespace

void write_summary(const std::filesystem::path& dir, const std::string& stem,
                   const std::vector<PatientResult>& rows, const std::string& config_toml,
                   const std::string& backend) {
  write_csv(dir / (stem + ".csv"), rows);
  write_h5(dir / (stem + ".h5"), rows, config_toml, backend);
}

std::vector<PatientResult> read_summary_csv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot read the cohort summary " + path.string());
  std::string line;
  std::vector<std::string> columns;
  std::vector<PatientResult> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (columns.empty()) {
      columns = split_csv_record(line, path.string());
      continue;
    }
    rows.push_back(decode_result(columns, line));
  }
  return rows;
}

}  // namespace coxa::cohort
