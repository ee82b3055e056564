// The "prepare from a CT" use case (`coxa prepare CT`, the demo and every cohort patient):
// read the CT, segment the hip (or take an external label file's segmentation), find the
// anterior pelvic plane, build the joint model and write model.h5 (temp name, renamed when
// complete).
#pragma once
#include <string>
#include <vector>

#include "coxa/config.hpp"
#include "io/json_writer.hpp"

namespace coxa::pipeline {

struct CtPrepareRequest {
  std::string input, series, side, out;
  std::string labels = {};                      // --labels SEG: an external segmentation
  std::vector<std::string> label_options = {};  // --label BONE=VALUE, as given
  int threads = 0;                              // CPU threads, 0 = all cores
};

// Writes the model; returns the summary that `--json` prints. Throws ConfigError (malformed
// --label, before any file is read), InputError, IoError.
JsonObject prepare_ct(const CtPrepareRequest& request, const Config& config);

}  // namespace coxa::pipeline
