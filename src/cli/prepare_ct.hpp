// `coxa prepare CT`: read the CT, segment the hip (or take an external label file's
// segmentation), build and write the joint model.
#pragma once
#include <string>
#include <vector>

#include "cli/common.hpp"

namespace coxa::cli {

struct CtPrepareRequest {
  std::string input, series, side, out;
  std::string labels = {};                      // --labels SEG: an external segmentation
  std::vector<std::string> label_options = {};  // --label BONE=VALUE, as given
};

int run_prepare_ct(const CtPrepareRequest& request, const GlobalOptions& global);

}  // namespace coxa::cli
