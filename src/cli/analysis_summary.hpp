// Shared by analyze and demo: run one analysis and write result.h5; print the summary.
#pragma once
#include <filesystem>
#include <string>

#include "cli/json_writer.hpp"
#include "coxa/config.hpp"
#include "coxa/contact_solver.hpp"
#include "coxa/joint_model.hpp"

namespace coxa::cli {

struct AnalysisRun {
  ContactResult result;
  ResolvedLoad load;
  double seconds = 0;
};

// Solves the unmoved pose and writes `out` (provenance, /model, /analysis) atomically.
AnalysisRun analyze_model(const JointModel& model, const Config& config,
                          const std::filesystem::path& out, const std::string& command);

JsonObject analysis_json(const AnalysisRun& run);
void log_analysis(const AnalysisRun& run);

}  // namespace coxa::cli
