// The subcommands of `coxa`. Each registers its options and returns the callback's exit code
// through run_* functions that throw coxa::Error on failure (main maps it to an exit code).
#pragma once
#include <CLI/CLI.hpp>
#include <functional>

#include "cli/common.hpp"

namespace coxa::cli {

// Registers the subcommand on `app`; sets `run` to its action when it is chosen.
void register_prepare(CLI::App& app, GlobalOptions& global, std::function<int()>& run);
void register_analyze(CLI::App& app, GlobalOptions& global, std::function<int()>& run);
void register_phantom(CLI::App& app, GlobalOptions& global, std::function<int()>& run);
void register_demo(CLI::App& app, GlobalOptions& global, std::function<int()>& run);
void register_sweep(CLI::App& app, GlobalOptions& global, std::function<int()>& run);
void register_report(CLI::App& app, GlobalOptions& global, std::function<int()>& run);
void register_cohort(CLI::App& app, GlobalOptions& global, std::function<int()>& run);

}  // namespace coxa::cli
