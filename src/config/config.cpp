// load_config: defaults, then the file, then each override (--set or a command-line shorthand
// for a key), then one validation pass over the merged result (so an override may fix a value
// the file got wrong).
#include "coxa/config.hpp"
#include "coxa/config_text.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "config/config_detail.hpp"
#include "coxa/error.hpp"

namespace coxa {
namespace {

using config_detail::Origins;
using config_detail::Source;

bool is_bare_word(std::string_view s) {
  if (s.empty()) return false;
  for (char ch : s) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '-' || ch == '_';
    if (!ok) return false;
  }
  return true;
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

toml::table parse_text(const std::string& text, const std::string& name);

toml::table parse_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw ConfigError(fmt::format("config file {} does not exist", name));
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError(fmt::format("config file {} is a directory, not a TOML file", name));
  }
  // Why: the size first, so a huge file is neither read into memory nor echoed back.
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > config_detail::kMaxConfigFileBytes) {
    throw ConfigError(fmt::format("config file {} is {} bytes: expected at most {} bytes (1 MiB); "
                                  "a config is a few kB of TOML (docs/limits.md)",
                                  name, bytes, config_detail::kMaxConfigFileBytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError(fmt::format("cannot read config file {}: {}", name, std::strerror(errno)));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(fmt::format("cannot read config file {}", name));
  return parse_text(text.str(), name);
}

toml::table parse_text(const std::string& text, const std::string& name) {
  if (text.size() > config_detail::kMaxConfigFileBytes) {
    throw ConfigError(fmt::format("config {} is {} bytes: expected at most {} bytes (1 MiB); "
                                  "a config is a few kB of TOML (docs/limits.md)",
                                  name, text.size(), config_detail::kMaxConfigFileBytes));
  }
  try {
    return toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    // toml++ calls a number past 64 bits a syntax error; to the user it is a value out of range.
    const std::string description(e.description());
    if (description.find("not representable in 64 bits") != std::string::npos)
      throw ConfigError(fmt::format("{}:{}:{}: integer out of range: {}; expected an integer from "
                                    "-9223372036854775808 to 9223372036854775807",
                                    name, e.source().begin.line, e.source().begin.column,
                                    config_detail::clip(description)));
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", name, e.source().begin.line,
                                  e.source().begin.column,
                                  config_detail::clip(std::string(e.description()))));
  }
}

// "section.key=value" -> the document `[section]\nkey = value`. The value is TOML (0.4,
// "normal", [0, 0, -1]); a bare word that is not TOML is taken as a string, so that
// `--set springs.model=normal` needs no shell-quoted quotes.
toml::table parse_override(const std::string& text, const std::string& full_origin) {
  const std::string origin = config_detail::clip(full_origin);
  const auto malformed = [&](std::string_view why) {
    return ConfigError(
        fmt::format("{}: malformed override ({}): expected section.key=value, "
                    "e.g. material.poisson_ratio=0.4",
                    origin, why));
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos) throw malformed("no '='");
  const std::string_view lhs = trim(std::string_view(text).substr(0, eq));
  const std::string_view value = trim(std::string_view(text).substr(eq + 1));
  const auto dot = lhs.find('.');
  if (dot == std::string_view::npos) throw malformed("no '.' between section and key");
  const std::string section(lhs.substr(0, dot));
  const std::string key(lhs.substr(dot + 1));
  // Restricting names to bare keys keeps the built document to exactly one section and key.
  if (!is_bare_word(section) || !is_bare_word(key)) {
    throw malformed("section and key must be single words joined by one '.'");
  }
  if (value.empty()) throw malformed("no value after '='");

  toml::table doc;
  try {
    doc = toml::parse(fmt::format("[{}]\n{} = {}\n", section, key, value));
  } catch (const toml::parse_error& e) {
    const std::string shown = config_detail::clip(std::string(value));
    // A number TOML cannot hold (99999999999999999999) is not a word to take as a string: no
    // accepted string value starts with a digit or a sign.
    const char first = value.front();
    const bool numeric = (first >= '0' && first <= '9') ||
                         ((first == '-' || first == '+') && value.size() > 1 &&
                          value[1] >= '0' && value[1] <= '9');
    if (numeric && value.find_first_not_of("+-0123456789_") == std::string_view::npos) {
      throw ConfigError(fmt::format("{}: {}.{} = {} is an integer out of range: expected an "
                                    "integer from -9223372036854775808 to 9223372036854775807 "
                                    "(and the key's own range, docs/config.md)",
                                    origin, section, key, shown));
    }
    if (!is_bare_word(value) || numeric) {
      throw ConfigError(
          fmt::format("{}: the value '{}' is not valid TOML ({}); quote a string "
                      "that is not a single word, e.g. key=\"a b\"",
                      origin, shown, config_detail::clip(std::string(e.description()))));
    }
    doc = toml::table{{section, toml::table{{key, std::string(value)}}}};
  }
  // A value with a newline could smuggle in more keys; refuse anything but one key.
  const toml::table* inner = doc.size() == 1 ? doc.get_as<toml::table>(section) : nullptr;
  if (inner == nullptr || inner->size() != 1) throw malformed("the value must be one TOML value");
  return doc;
}

}  // namespace

Config load_config_with_origins(const std::optional<std::filesystem::path>& file,
                                const std::vector<ConfigOverride>& overrides) {
  Config config;
  Origins origins;
  if (file) {
    const toml::table doc = parse_file(*file);
    config_detail::apply_document(doc, Source{file->string(), true}, config, origins);
  }
  for (const ConfigOverride& o : overrides) {
    const toml::table doc = parse_override(o.assignment, o.origin);
    config_detail::apply_document(doc, Source{o.origin, false}, config, origins);
  }
  config_detail::validate_with_origins(config, &origins);
  return config;
}

Config load_config_text(const std::string& text, const std::string& name) {
  Config config;
  Origins origins;
  config_detail::apply_document(parse_text(text, name), Source{name, true}, config, origins);
  config_detail::validate_with_origins(config, &origins);
  return config;
}

Config load_config(const std::optional<std::filesystem::path>& file,
                   const std::vector<std::string>& overrides) {
  std::vector<ConfigOverride> with_origins;
  for (const std::string& text : overrides) with_origins.push_back(set_override(text));
  return load_config_with_origins(file, with_origins);
}

ConfigOverride set_override(const std::string& assignment) {
  return {assignment, "--set " + assignment};
}

namespace config_detail {
std::string clip(const std::string& text) {
  if (text.size() <= kMaxQuotedChars) return text;
  return fmt::format("{}... ({} characters)", text.substr(0, kMaxQuotedChars), text.size());
}
}  // namespace config_detail

std::string toml_float(double v) { return config_detail::format_double(v); }

}  // namespace coxa
