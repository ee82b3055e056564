// The `coxa` executable: parses the command line, runs one subcommand, and maps failures to
// the documented exit codes (0 done, 1 internal, 2 usage/config, 3 bad input, 4 no answer).
#include <spdlog/spdlog.h>

#include <iostream>

#include "cli/commands.hpp"
#include "coxa/error.hpp"
#include "io/atomic_path.hpp"

int main(int argc, char** argv) {
  using namespace coxa;
  CLI::App app{"coxa: hip contact mechanics and osteotomy planning (RBSM after Kawai)"};
  app.set_version_flag("--version", std::string("coxa ") + COXA_VERSION);
  app.require_subcommand(1);
  cli::GlobalOptions global;
  std::function<int()> run;
  cli::register_demo(app, global, run);
  cli::register_phantom(app, global, run);
  cli::register_prepare(app, global, run);
  cli::register_analyze(app, global, run);
  cli::register_sweep(app, global, run);
  cli::register_report(app, global, run);
  cli::register_cohort(app, global, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : static_cast<int>(ExitCode::usage);
  }
  // Before any output is opened: Ctrl-C or a scheduler's SIGTERM removes the run's temporaries
  // and exits 130 / 143 (docs/limits.md).
  install_signal_cleanup();
  try {
    cli::setup_logging(global);
    return run ? run() : static_cast<int>(ExitCode::usage);
  } catch (const Error& e) {
    std::cerr << "coxa: error: " << e.what() << std::endl;
    return static_cast<int>(e.exit_code());
  } catch (const std::exception& e) {
    std::cerr << "coxa: internal error: " << e.what() << std::endl;
    return static_cast<int>(ExitCode::internal);
  }
}
