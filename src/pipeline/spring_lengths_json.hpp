// The spring-length summary (spring_lengths.hpp) as the `--json` object both prepare paths print.
#pragma once
#include <string>

#include "coxa/spring_lengths.hpp"
#include "io/json_writer.hpp"

namespace coxa::pipeline {

inline JsonObject spring_lengths_json(const SpringLengthSummary& s) {
  JsonObject percentiles;
  for (std::size_t i = 0; i < s.percentile_mm.size(); ++i)
    percentiles.num("p" + std::to_string(spring_length_percentiles[i]), s.percentile_mm[i]);
  JsonObject j;
  j.object("percentiles_mm", percentiles)
      .num("floor_mm", s.floor_mm)
      .integer("springs_on_floor", static_cast<long long>(s.springs_on_floor))
      .num("area_on_floor_pct", s.area_on_floor_pct);
  if (s.warning) j.str("warning", *s.warning);
  return j;
}

}  // namespace coxa::pipeline
