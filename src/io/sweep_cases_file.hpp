// /sweep/cases of sweep.h5 (docs/hdf5-layout.md): the per-case per-pose maps of a sweep with
// several load cases (load.cases), their one writer and reader. A sweep without cases writes
// no /sweep/cases: its file is the one-load layout of io/sweep_file.hpp.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "coxa/sweep.hpp"
#include "coxa/pose_grid.hpp"
#include "io/hdf5_file.hpp"
#include "io/pose_maps_writer.hpp"

namespace coxa {

class SweepCasesWriter {
 public:
  // Creates /sweep/cases/<name>/{peak_pressure_mpa, mean_pressure_mpa, contact_area_mm2,
  // status} (the grid's shape, as /sweep's maps) and the case table (names, objective, each
  // case's load).
  SweepCasesWriter(h5::File& file, const std::vector<LoadCaseParams>& cases,
                   LoadObjective objective, PoseGrid grid);
  // The chunk's case_outcomes (chunks in pose order, as the driver gives them).
  void write_chunk(const SweepChunk& chunk);
  // Case k's peak at a flat pose (kept for the optimum's per-case peaks); NaN if failed.
  double peak_pressure_mpa(std::size_t k, std::size_t flat) const { return peak_[k][flat]; }
  // Each case's peak at `flat` (the optimum) and at the unmoved pose (`baseline`, one per case)
  // as attributes of its group.
  void write_result(bool optimum_found, std::size_t optimum_flat,
                    const std::vector<ContactResult>& baseline);
  std::size_t cases() const { return names_.size(); }

 private:
  h5::File& file_;
  std::vector<std::string> names_;
  PoseGrid grid_;
  std::size_t written_ = 0;
  PoseMapsWriter maps_;  // per case: the three float maps, then status
  std::vector<std::vector<double>> peak_;  // [case][flat]
};

// One case of a sweep file as read back.
struct SweepFileCase {
  std::string name;
  std::vector<double> peak_pressure_mpa;  // per pose, the grid's flat order; NaN = failed
  std::vector<std::int32_t> status;
  double weight = 1.0;
};
// The cases of a sweep file in order (empty for a one-load sweep) and the objective's name.
std::vector<SweepFileCase> read_sweep_cases(const h5::File& file, std::string* objective = nullptr);

}  // namespace coxa
