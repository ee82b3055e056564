// Each patient of `coxa cohort` runs in a child process: this executable again, as
// `coxa cohort MANIFEST --out DIR --only-row I ...`, so that a crash in one patient (a
// library's failed assertion on a corrupt DICOM file, a segfault, the OOM killer) fails that
// patient only. The child prints "prepared" on stdout once its CT is out of memory, then
// "result <record>" (or "skipped <record>" under --resume); the parent holds one of the
// --max-cts slots from the child's start to "prepared". A child that dies without a result
// becomes a failed row ("crashed: ...", the last line it wrote to stderr), with a patient
// folder holding its log as far as it got.
#pragma once
#include <filesystem>
#include <semaphore>
#include <string>
#include <vector>

#include "cohort/manifest.hpp"
#include "cohort/patient_result.hpp"

namespace coxa::cli {

struct ChildCommand {
  std::filesystem::path executable;   // /proc/self/exe
  std::vector<std::string> args;      // after argv[0], without --only-row
  std::filesystem::path out_dir;
  std::counting_semaphore<>* ct_slots = nullptr;
};

cohort::PatientResult run_patient_in_child(const cohort::ManifestRow& row,
                                           const ChildCommand& command);

// The child's side: the lines the parent reads.
void report_prepared();
void report_result(const cohort::PatientResult& result);

}  // namespace coxa::cli
