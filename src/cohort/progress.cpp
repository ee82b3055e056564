#include "cohort/progress.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace coxa::cohort {

namespace {
std::string duration_text(double s) {
  if (!std::isfinite(s)) return "?";
  if (s < 90) return fmt::format("{:.0f} s", s);
  if (s < 5400) return fmt::format("{:.0f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

std::string outcome(const PatientResult& r) {
  if (!r.ok) return "failed: " + r.error;
  if (r.skipped) return "skipped (complete)";
  return fmt::format("ok: LCE {:.1f} -> {:.1f} deg, peak {:.2f} -> {:.2f} MPa ({:.0f} s)",
                     r.lce_deg_before, r.lce_deg_after, r.baseline_peak_mpa, r.optimal_peak_mpa,
                     r.total_seconds);
}
}  // namespace

ProgressMode progress_mode(bool quiet) {
  if (quiet) return ProgressMode::quiet;
  return ::isatty(STDERR_FILENO) ? ProgressMode::bar : ProgressMode::lines;
}

CohortProgress::CohortProgress(ProgressMode mode, std::size_t total)
    : mode_(mode), total_(total), start_(std::chrono::steady_clock::now()) {}

void CohortProgress::patient_done(const PatientResult& r) {
  ++done_;
  if (!r.ok) ++failed_;
  if (r.skipped) ++skipped_;
  // Why: patients skipped by --resume take no time and would make the ETA too hopeful.
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::size_t computed = done_ - skipped_;
  const double eta = computed == 0 ? (done_ == total_ ? 0.0 : std::nan(""))
                                   : s / static_cast<double>(computed) *
                                         static_cast<double>(total_ - done_);
  if (mode_ == ProgressMode::quiet) return;
  if (mode_ == ProgressMode::lines) {
    spdlog::info("[{}/{}] {} {}; ETA {}", done_, total_, r.patient_id, outcome(r),
                 duration_text(eta));
    return;
  }
  const int width = 30;
  const int filled = static_cast<int>(width * static_cast<double>(done_) / static_cast<double>(total_));
  // Why: clear the bar's line, print the patient's line above it, then redraw the bar.
  std::fprintf(stderr, "\r\033[K%s %s\n[%s%s] %zu/%zu patients, %zu failed, ETA %s ",
               r.patient_id.c_str(), outcome(r).c_str(),
               std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), done_, total_,
               failed_, duration_text(eta).c_str());
  if (done_ == total_) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace coxa::cohort
