// One patient's folder, DIR/<patient_id>/: model.h5, result.h5 (pre-operative analysis),
// sweep.h5, patient.log and status.csv (the patient's summary row). The whole folder is
// built under a temporary name (DIR/<patient_id>.tmp-PID-N) and renamed into place when the
// patient is finished, ok or failed, so a kill leaves either the previous folder or the new
// complete one, plus a temporary that --resume removes.
#pragma once
#include <filesystem>
#include <optional>
#include <string>

#include "cohort/patient_result.hpp"

namespace coxa::cohort {

inline constexpr const char* kStatusFile = "status.csv";

// The folder's result when it is complete and valid for these inputs: status.csv parses, says
// ok, names this patient and carries `inputs_key`; model.h5, result.h5 and sweep.h5 open and
// hold /model, /analysis and /sweep/optimum. Anything else: nullopt (the patient is redone).
std::optional<PatientResult> completed_result(const std::filesystem::path& folder,
                                              const std::string& patient_id,
                                              const std::string& inputs_key);

// Removes DIR/<patient_id>.tmp-* left by a killed run (never another patient's).
void remove_leftovers(const std::filesystem::path& out_dir, const std::string& patient_id);

// Writes folder/status.csv (header + one record, inputs_key included) atomically.
void write_status(const std::filesystem::path& folder, const PatientResult& result);

// A short stable fingerprint (FNV-1a 64, hex) of a text, e.g. a row's resolved inputs.
std::string fingerprint(const std::string& text);

}  // namespace coxa::cohort
