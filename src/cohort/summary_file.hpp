// The cohort summary, one row per patient in manifest order, as CSV and as HDF5 (both written
// under a temporary name and renamed). HDF5 layout (docs/hdf5-layout.md): root provenance
// attributes, and /cohort/<column> (n) for every summary column: float64 with units for the
// numbers (NaN where not measured), int32 for counts and codes, variable-length strings for
// text; /cohort/status is an int32 enum (0 ok, 1 failed) with its names as an attribute.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "cohort/patient_result.hpp"

namespace coxa::cohort {

// `stem` is e.g. "cohort_summary" or "cohort_summary.shard-0-of-4"; writes stem.csv, stem.h5.
void write_summary(const std::filesystem::path& dir, const std::string& stem,
                   const std::vector<PatientResult>& rows, const std::string& config_toml,
                   const std::string& backend);

// Reads a summary CSV back (tests, merging shards); ConfigError if malformed.
std::vector<PatientResult> read_summary_csv(const std::filesystem::path& path);

}  // namespace coxa::cohort
