// `coxa prepare CT`: read the CT, segment the hip, build and write the joint model.
#pragma once
#include <string>

#include "cli/common.hpp"

namespace coxa::cli {

struct CtPrepareRequest {
  std::string input, series, side, out;
};

int run_prepare_ct(const CtPrepareRequest& request, const GlobalOptions& global);

}  // namespace coxa::cli
