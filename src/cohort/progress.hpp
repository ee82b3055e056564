// Cohort progress on stderr: a redrawn bar with the ETA on a terminal, one log line per
// finished patient otherwise, nothing when quiet. Called on rank 0, one call at a time.
#pragma once
#include <chrono>
#include <cstddef>

#include "cohort/patient_result.hpp"

namespace coxa::cohort {

enum class ProgressMode { quiet, lines, bar };

// bar when stderr is a terminal, else lines; quiet wins.
ProgressMode progress_mode(bool quiet);

class CohortProgress {
 public:
  CohortProgress(ProgressMode mode, std::size_t total);
  void patient_done(const PatientResult& result);
  std::size_t done() const { return done_; }
  std::size_t failed() const { return failed_; }

 private:
  ProgressMode mode_;
  std::size_t total_, done_ = 0, failed_ = 0, skipped_ = 0;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace coxa::cohort
