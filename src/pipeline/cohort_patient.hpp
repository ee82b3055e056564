// One patient of `coxa cohort`: config of its row, prepare (CT -> model.h5), pre-operative
// analysis (result.h5), sweep (sweep.h5), optimum; its folder built under a temporary name
// and renamed when done (cohort/patient_folder.hpp). Never throws for the patient's own
// failures: they come back as a failed result with the stage and the reason.
#pragma once
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "cohort/manifest.hpp"
#include "cohort/patient_result.hpp"

namespace coxa::pipeline {

struct CohortContext {
  std::filesystem::path out_dir;
  std::string config_file;           // --config shared by every row ("" = none)
  std::vector<std::string> overrides;  // --set shared by every row, before the row's own
  std::string backend = "auto";      // sweep backend: auto | cpu | cuda
  int threads = 1;                   // CPU threads for one patient's segmentation and sweep
  bool resume = false;               // skip patients whose folder is complete and valid
  std::function<void()> prepared;    // called once the CT is prepared (and out of memory)
};

// The reason as one line, the CT's path replaced by "<ct>": outputs never name more of the
// patient than the manifest's id, and a path may hold a name.
std::string clean_reason(std::string text, const std::filesystem::path& ct);

// Runs the row in this process (the child of cohort_child.hpp); the caller has removed the
// patient's leftover temporaries.
cohort::PatientResult run_cohort_patient(const cohort::ManifestRow& row, const CohortContext& ctx);

}  // namespace coxa::pipeline
