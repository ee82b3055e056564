// A model's coverage (model_types.hpp) as the `--json` object both prepare paths print; empty
// when the model has none.
#pragma once
#include <optional>

#include "coxa/model_types.hpp"
#include "io/json_writer.hpp"

namespace coxa::pipeline {

inline JsonObject coverage_json(const std::optional<Coverage>& c) {
  JsonObject j;
  if (c)
    j.num("lce_deg", c->lce_deg)
        .num("ace_deg", c->ace_deg)
        .num("acetabular_index_deg", c->acetabular_index_deg)
        .num("head_coverage_pct", c->head_coverage_pct);
  return j;
}

}  // namespace coxa::pipeline
