// Per-patient log files in a cohort. Library code logs through spdlog's default logger, which
// is global; the cohort installs a default logger whose one sink routes each line by the
// thread that logs it: a thread working on a patient (inside a PatientLogScope) writes to that
// patient's log file only, every other thread to the console. Every stage of one patient runs
// on the thread that owns it (the sweep's own worker threads do not log), so patient.log holds
// exactly that patient's lines and the console holds the cohort's.
#pragma once
#include <filesystem>
#include <memory>

namespace coxa::cohort {

// Replaces spdlog's default logger: info and above to the patient logs; on the console info
// and above, or warnings only when console_quiet.
void install_cohort_logging(bool console_quiet);

// While alive, this thread's log lines go to `path` (created or truncated).
class PatientLogScope {
 public:
  explicit PatientLogScope(const std::filesystem::path& path);
  ~PatientLogScope();
  PatientLogScope(const PatientLogScope&) = delete;
  PatientLogScope& operator=(const PatientLogScope&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coxa::cohort
