// coxa error types. Every exception the library throws derives from coxa::Error and
// carries the process exit code the CLI should return (README.md, "Exit codes").
// Library code never calls exit(); per-pose failures are a SolveStatus, not an exception.
#pragma once
#include <stdexcept>
#include <string>

namespace coxa {

// Documented exit codes of the `coxa` executable.
enum class ExitCode : int {
  ok = 0,
  internal = 1,       // a bug or an unexpected failure
  usage = 2,          // bad command line or config value
  bad_input = 3,      // unreadable or implausible input data (CT, mesh, model file)
  no_answer = 4,      // the analysis could not produce an answer for a requested pose
};

class Error : public std::runtime_error {
 public:
  Error(const std::string& what, ExitCode code) : std::runtime_error(what), code_(code) {}
  ExitCode exit_code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

// A config key or command-line value is missing, malformed or out of range.
class ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& what) : Error(what, ExitCode::usage) {}
};

// An input file (mesh, CT, model.h5) cannot be read or holds implausible data.
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(what, ExitCode::bad_input) {}
};

// Writing an output failed (disk full, permissions, HDF5 error).
class IoError : public Error {
 public:
  explicit IoError(const std::string& what) : Error(what, ExitCode::internal) {}
};

// A backend was requested that this build or this machine cannot provide.
class BackendUnavailable : public Error {
 public:
  explicit BackendUnavailable(const std::string& what) : Error(what, ExitCode::usage) {}
};

// The analysis of a single requested pose produced no answer (CLI exit code 4).
class NoAnswerError : public Error {
 public:
  explicit NoAnswerError(const std::string& what) : Error(what, ExitCode::no_answer) {}
};

}  // namespace coxa
