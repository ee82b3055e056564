// Internals shared by the config parser, validator and writer (not part of the public API).
#pragma once
#include <toml++/toml.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

#include "coxa/config.hpp"

namespace coxa::config_detail {

// The largest config file read (1 MiB): a whole config with comments is a few kB, so a larger
// file is not a config; refused (exit 2) before it is read.
inline constexpr std::uintmax_t kMaxConfigFileBytes = 1u << 20;
// The most characters of a value (or of an override's text) an error message quotes: a 50 MB
// string must not be echoed to stderr whole.
inline constexpr std::size_t kMaxQuotedChars = 80;

// `text` cut to kMaxQuotedChars, ending in "... (N characters)" when cut.
std::string clip(const std::string& text);

// Where each key got its value, so a range error found after everything is merged can still
// say which file line or which --set override to fix. Key: "section.key"; value: "cfg.toml:12"
// or the override's origin ("--set section.key=value", "--anterior -10:40:5"). Keys left at
// their defaults are absent.
using Origins = std::map<std::string, std::string>;

// Where a TOML document came from: a file (errors then name its lines) or one override.
struct Source {
  std::string name;  // the file path as given, or the override's origin
  bool is_file = false;
};

// Applies every key of `doc` to `config`, recording each key's origin. Throws ConfigError for
// an unknown section or key, a wrong type, a non-finite number or a schema other than 1.
// Ranges are left to validate_with_origins, once the file and all overrides are merged.
void apply_document(const toml::table& doc, const Source& source, Config& config, Origins& origins);

// validate() with error messages prefixed by the origin of the offending key.
void validate_with_origins(const Config& config, const Origins* origins);

// Shortest text that parses back to exactly `v`, always spelled as a TOML float ("15.0").
std::string format_double(double v);

// `s` as a TOML basic string, quotes included.
std::string quote(const std::string& s);

}  // namespace coxa::config_detail
