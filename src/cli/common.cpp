#include "cli/common.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <system_error>

#include "coxa/error.hpp"
#include <unistd.h>

namespace coxa::cli {

void add_global_options(CLI::App& app, GlobalOptions& o) {
  app.add_option("--config", o.config_file, "TOML config file (schema = 1); see docs/config.md");
  app.add_option("--set", o.overrides,
                 "Override one config key, section.key=value (repeatable, beats --config)");
  app.add_flag("--json", o.json, "Print a machine-readable summary on stdout (logs go to stderr)");
  app.add_flag("--quiet", o.quiet, "Only warnings and errors on stderr");
  app.add_flag("--verbose", o.verbose, "Also the steps' details on stderr (debug log)");
  app.add_option("--threads", o.threads, "CPU threads (0 = all cores)")->check(CLI::NonNegativeNumber);
}

void setup_logging(const GlobalOptions& o) {
  auto logger = spdlog::stderr_color_mt("coxa");
  logger->set_pattern("[%H:%M:%S] %^%l%$: %v");
  logger->set_level(o.quiet || o.json ? spdlog::level::warn
                    : o.verbose      ? spdlog::level::debug
                                     : spdlog::level::info);
  spdlog::set_default_logger(logger);
}

Config resolve_config(const GlobalOptions& o, const std::vector<ConfigOverride>& shorthands) {
  std::optional<std::filesystem::path> file;
  if (!o.config_file.empty()) file = o.config_file;
  std::vector<ConfigOverride> overrides;
  for (const std::string& text : o.overrides) overrides.push_back(set_override(text));
  overrides.insert(overrides.end(), shorthands.begin(), shorthands.end());
  return load_config_with_origins(file, overrides);
}

pipeline::ProgressStyle progress_style(const GlobalOptions& o) {
  if (o.quiet || o.json) return pipeline::ProgressStyle::none;
  return isatty(2) ? pipeline::ProgressStyle::bar : pipeline::ProgressStyle::log_lines;
}

namespace {
bool same_path(const std::filesystem::path& a, const std::filesystem::path& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return false;
  const fs::path cb = fs::weakly_canonical(b, ec);
  return !ec && ca == cb;
}
}  // namespace

void refuse_output_over_input(const std::string& command, const std::string& output,
                              const std::vector<std::pair<std::string, std::string>>& inputs) {
  if (output.empty()) return;
  for (const auto& [label, input] : inputs) {
    if (input.empty() || !same_path(output, input)) continue;
    throw ConfigError(command + ": --out '" + output + "' is the same path as the " + label +
                      " '" + input + "'; expected a different output path (writing it would " +
                      "replace the input)");
  }
}

void print_json(const GlobalOptions& o, const std::string& json) {
  if (o.json) std::cout << json << std::endl;
}

}  // namespace coxa::cli
