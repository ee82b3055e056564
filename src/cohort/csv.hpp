// The CSV dialect of cohort manifests and summaries (RFC 4180): comma-separated fields, a
// field in double quotes may hold commas and doubled quotes (""), one record per line.
#pragma once
#include <string>
#include <vector>

namespace coxa::cohort {

// Splits one record into its fields; surrounding spaces of unquoted fields are trimmed.
// Throws ConfigError naming `where` (e.g. "manifest.csv line 4") on an unterminated quote.
std::vector<std::string> split_csv_record(const std::string& line, const std::string& where);

// The field as written: quoted when it holds a comma, a quote, a newline or edge spaces.
std::string csv_field(const std::string& value);

// Fields joined with commas, each through csv_field.
std::string csv_record(const std::vector<std::string>& fields);

}  // namespace coxa::cohort
