#include "cohort/manifest.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <map>

#include "cohort/csv.hpp"
#include "coxa/error.hpp"

namespace coxa::cohort {

namespace {
const char* const kRequired[] = {"patient_id", "ct", "side", "body_mass_kg"};

bool is_override_column(const std::string& name) {
  const auto dot = name.find('.');
  return dot != std::string::npos && dot > 0 && dot + 1 < name.size() &&
         name.find_first_of(" =\"") == std::string::npos;
}
}  // namespace

void check_patient_id(const std::string& id, const std::string& where) {
  const auto bad = [&](const std::string& why) {
    return ConfigError(fmt::format("{}: patient_id '{}' {}; expected 1-64 characters of "
                                   "A-Z a-z 0-9 _ . - not starting with '.'",
                                   where, id, why));
  };
  if (id.empty()) throw bad("is empty");
  if (id.size() > 64) throw bad("is longer than 64 characters");
  if (id.front() == '.') throw bad("starts with '.'");
  // Why: DIR/<id> must not be taken for a summary file or another patient's temporary folder.
  if (id.rfind("cohort_summary", 0) == 0) throw bad("starts with 'cohort_summary'");
  if (id.find(".tmp-") != std::string::npos) throw bad("holds '.tmp-'");
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) throw bad(fmt::format("holds '{}' (a path separator or other unsafe character)", c));
  }
}

Manifest read_manifest(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("cannot read the manifest {}", path.string()));
  Manifest m;
  m.path = path;
  const std::filesystem::path base = path.parent_path();
  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string> header;
  std::map<std::string, std::size_t> column;  // name -> position
  std::map<std::string, std::size_t> id_line;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // UTF-8 BOM
    if (line.find_first_not_of(" \t,") == std::string::npos) continue;          // blank row
    const std::string where = fmt::format("{} line {}", path.string(), line_no);
    std::vector<std::string> fields = split_csv_record(line, where);
    if (header.empty()) {
      header = fields;
      for (std::size_t i = 0; i < header.size(); ++i) {
        if (!column.emplace(header[i], i).second)
          throw ConfigError(fmt::format("{}: column '{}' appears twice", where, header[i]));
      }
      for (const char* name : kRequired)
        if (!column.count(name))
          throw ConfigError(fmt::format("{}: the header has no '{}' column; required: "
                                        "patient_id, ct, side, body_mass_kg",
                                        where, name));
      for (const auto& name : header) {
        if (std::find(std::begin(kRequired), std::end(kRequired), name) != std::end(kRequired))
          continue;
        if (!is_override_column(name))
          throw ConfigError(fmt::format("{}: unknown column '{}'; extra columns must be config "
                                        "keys named section.key (e.g. load.preset)",
                                        where, name));
        m.override_columns.push_back(name);
      }
      continue;
    }
    if (fields.size() != header.size())
      throw ConfigError(fmt::format("{}: {} fields; the header has {}", where, fields.size(),
                                    header.size()));
    ManifestRow row;
    row.index = m.rows.size();
    row.line = line_no;
    row.patient_id = fields[column.at("patient_id")];
    check_patient_id(row.patient_id, where);
    if (auto [it, fresh] = id_line.emplace(row.patient_id, line_no); !fresh)
      throw ConfigError(fmt::format("{}: patient_id '{}' is already used on line {}", where,
                                    row.patient_id, it->second));
    const std::string ct = fields[column.at("ct")];
    // An absolute path stays as it is (operator/ keeps an absolute right-hand side).
    row.ct = ct.empty() ? std::filesystem::path() : base / std::filesystem::path(ct);
    row.side = fields[column.at("side")];
    row.body_mass_kg = fields[column.at("body_mass_kg")];
    for (const auto& name : m.override_columns) {
      const std::string& value = fields[column.at(name)];
      if (!value.empty()) row.overrides.push_back(name + "=" + value);
    }
    m.rows.push_back(std::move(row));
  }
  if (header.empty()) throw ConfigError(fmt::format("{}: empty manifest (no header row)", path.string()));
  if (m.rows.empty()) throw ConfigError(fmt::format("{}: no patient rows", path.string()));
  return m;
}

}  // namespace coxa::cohort
