// The cohort manifest: a CSV file with a header row and one row per patient.
// Required columns: patient_id, ct, side, body_mass_kg. Any other column must be named
// section.key and is a per-row config override (an empty cell = no override for that row).
// The manifest as a whole is refused (ConfigError, exit 2) for a missing column, an unknown
// column, a duplicate or unsafe patient_id, or a ragged row; a bad value in one row (a body
// mass of -3, side "up") fails that patient only, when it is run.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace coxa::cohort {

struct ManifestRow {
  std::size_t index = 0;                // 0-based position among the data rows
  std::size_t line = 0;                 // 1-based line in the file (for messages)
  std::string patient_id;               // [A-Za-z0-9_.-], 1-64 chars, not starting with '.'
                                        // or cohort_summary, without '.tmp-'
  std::filesystem::path ct;             // resolved against the manifest's folder
  std::string side;                     // as written; checked when the patient runs
  std::string body_mass_kg;             // as written; becomes load.body_mass_kg=<value>
  std::vector<std::string> overrides;   // "section.key=value" from the extra columns
};

struct Manifest {
  std::filesystem::path path;
  std::vector<std::string> override_columns;  // the section.key columns, in file order
  std::vector<ManifestRow> rows;              // file order
};

Manifest read_manifest(const std::filesystem::path& path);

// Throws ConfigError when `id` cannot name a patient folder safely; `where` names the row.
void check_patient_id(const std::string& id, const std::string& where);

}  // namespace coxa::cohort
