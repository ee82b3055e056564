// The "analyze" use case (`coxa analyze`, the demo, every cohort patient): solve the unmoved
// pose and write result.h5; its summary for --json and the log.
#pragma once
#include <filesystem>
#include <string>

#include "io/json_writer.hpp"
#include "coxa/config.hpp"
#include "coxa/contact_solver.hpp"
#include "coxa/model_types.hpp"

namespace coxa::pipeline {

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

}  // namespace coxa::pipeline
