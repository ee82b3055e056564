// What every coxa command shares: the global options, logging, config resolution.
#pragma once
#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coxa/config.hpp"
#include "pipeline/sweep_case.hpp"

namespace coxa::cli {

struct GlobalOptions {
  std::string config_file;
  std::vector<std::string> overrides;  // --set section.key=value
  bool json = false;
  bool quiet = false;
  bool verbose = false;  // debug log on stderr (--quiet and --json win)
  int threads = 0;  // 0 = all cores
};

// Adds --config, --set, --json, --quiet, --threads to a (sub)command.
void add_global_options(CLI::App& app, GlobalOptions& options);

// Logging to stderr: info by default, warnings only with --quiet or --json.
void setup_logging(const GlobalOptions& options);

// --config, then every --set, then each of `shorthands`: the overrides of a command's own
// options that stand for a config key (e.g. --anterior for sweep.anterior_deg), so they are
// parsed and range-checked by the same rules, with the same messages, as a --set of that key,
// and beat a --set of it.
Config resolve_config(const GlobalOptions& options,
                      const std::vector<ConfigOverride>& shorthands = {});

// How a long run shows its progress: nothing under --quiet or --json, a redrawn bar on a
// terminal, else log lines.
pipeline::ProgressStyle progress_style(const GlobalOptions& options);

// Throws ConfigError (exit 2) when `output` names the same file or folder as one of `inputs`
// (label, path; empty paths are skipped), before anything is written: `coxa analyze ms.h5 --out ms.h5` would otherwise replace the model with a result.
// Compared by std::filesystem::equivalent where both exist (hard links, symlinks), else by
// weakly_canonical paths.
void refuse_output_over_input(
    const std::string& command, const std::string& output,
    const std::vector<std::pair<std::string, std::string>>& inputs);

// Prints the --json summary (stdout) or nothing.
void print_json(const GlobalOptions& options, const std::string& json);

}  // namespace coxa::cli
