// The /sweep group of sweep.h5 (docs/hdf5-layout.md): its one writer and its one
// reader, as model_file.hpp is for /model. The writer streams chunk by chunk as the sweep
// runs, so memory stays bounded by one chunk (plus a few numbers per pose for the optimum):
// datasets are created up front at their final (na, nl[, m]) shape and filled by hyperslabs
// in pose order. The grid's axes (coxa/pose_grid.hpp) give the datasets' shape: (na, nl) for
// the default anterior x lateral grid, (n1, ..., nk) for an N-D one.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "coxa/coverage.hpp"
#include "coxa/coverage_limits.hpp"
#include "io/hdf5_file.hpp"
#include "io/pose_maps_writer.hpp"
#include "coxa/optimum.hpp"
#include "coxa/sweep.hpp"

namespace coxa {

// The per-pose datasets' layout of a grid, shared by every /sweep writer: their dimensions (the
// grid's shape), their chunked, deflated storage (whole rows of the last axis, about 8k values a
// chunk: PoseMapsWriter fills them), and the row pieces (hyperslabs along the last, fastest axis)
// of the poses [first, first + count): write(offset, extent, i, len) for poses
// first + i .. first + i + len - 1 (the pressure maps' writes).
std::vector<h5::hsize> sweep_dims(const PoseGrid& grid);
h5::Storage sweep_storage(const PoseGrid& grid);
using RowPieceWriter = std::function<void(const std::vector<h5::hsize>& offset,
                                          const std::vector<h5::hsize>& extent, std::size_t i,
                                          std::size_t len)>;
void for_each_row_piece(const PoseGrid& grid, std::size_t first, std::size_t count,
                        const RowPieceWriter& write);

class SweepWriter {
 public:
  // Creates one axis dataset per swept motion (/sweep/anterior_deg, /sweep/lateral_deg,
  // /sweep/axial_deg, ...), the `dimensions` attribute naming them in order, and the empty
  // per-pose datasets shaped by the grid; with `fields`, /sweep/pressure_mpa (grid shape,
  // triangles) float32, chunked and deflated.
  SweepWriter(h5::File& file, PoseGrid grid, std::size_t triangles, bool fields);
  // The default 2-D grid (anterior_deg x lateral_deg).
  SweepWriter(h5::File& file, std::vector<double> anterior_deg, std::vector<double> lateral_deg,
              std::size_t triangles, bool fields)
      : SweepWriter(file, PoseGrid::plane(std::move(anterior_deg), std::move(lateral_deg)),
                    triangles, fields) {}

  // Writes one chunk of the sweep (chunks must arrive in pose order, as the pose driver, Backend::sweep, gives).
  void write_chunk(const SweepChunk& chunk);

  // After the last chunk: /sweep/optimum, /sweep/baseline and the low-pressure zone (na x nl,
  // anterior-major; the optimum's rules, coxa/optimum.hpp, decide it).
  void write_result(const SweepOptimum& optimum, const ContactResult& baseline,
                    const Coverage& baseline_coverage, const std::vector<std::uint8_t>& zone,
                    double zone_margin_pct);

  std::size_t poses() const { return grid_.pose_count(); }
  const PoseGrid& grid() const { return grid_; }
  std::size_t poses_written() const { return written_; }
  std::size_t failed_poses() const { return failed_; }
  // Everything find_optimum needs (the flat per-pose arrays kept for it); `admissible` is the
  // coverage limits' verdict (judge_coverage over coverage()), nullptr = no limit applied.
  OptimumSearch optimum_search(const std::vector<std::uint8_t>* admissible) const;
  // Every pose's coverage, flat (NaN until written).
  const std::vector<Coverage>& coverage() const { return coverage_; }
  // /sweep/broken_limit (na, nl) int8: -1 within every limit, else the first limit broken
  // (attribute `names`: "-1:none,0:lce_deg,..."; `limits`: the limits applied, with units).
  void write_limits(const Admissibility& admissibility, const CoverageLimits& limits);

 private:
  h5::File& file_;
  PoseGrid grid_;
  std::vector<double> anterior_, lateral_;  // the grid's anterior and lateral axes (or empty)
  std::size_t triangles_ = 0;
  bool fields_ = false;
  std::size_t written_ = 0, failed_ = 0;
  PoseMapsWriter maps_;  // the per-pose datasets: kFloat's, then iterations and status
  std::vector<double> peak_, lce_;
  std::vector<Coverage> coverage_;
  std::vector<std::int32_t> status_;
};

// What a finished sweep file records besides its per-pose datasets: the grid's axes and the
// peak pressure over it, the low-pressure zone, the optimum and the unmoved baseline.
// For an N-D grid the 2-D fields (peak, zone) are the anterior x lateral slice through the
// optimum's other motions (through the pose nearest the unmoved one without an optimum);
// `slice_poses` maps the slice back to the grid and `slice_text` says where it lies.
struct SweepFileSummary {
  PoseGrid grid;                                  // every axis of the file, in order
  std::vector<double> anterior_deg, lateral_deg;  // na, nl
  std::vector<double> peak_pressure_mpa;          // na x nl, anterior-major; NaN = failed
  std::vector<std::uint8_t> low_pressure_zone;    // na x nl (zeros when the file has none)
  std::vector<std::size_t> slice_poses;           // na x nl: the grid's flat index of each
  std::string slice_text;                         // "" (2-D) or "axial_deg = 5, medial_mm = 2"
  double zone_margin_pct = 0;                     // 0 without a zone; NaN if its margin is missing
  bool optimum_found = false;
  double optimum_anterior_deg = 0, optimum_lateral_deg = 0, optimum_peak_pressure_mpa = 0;
  Pose optimum_pose;                              // every motion of the optimum
  std::size_t optimum_index = 0;                  // the grid's flat index of the pose nearest the optimum
  std::size_t optimum_slice_index = 0;            // its index in the slice (ia * nl + il)
  Coverage baseline_coverage;                     // the unmoved pose's, NaN where not measured
  bool has_fields = false;                        // /sweep/pressure_mpa is present
};

// True when `file` holds a sweep (its per-pose peak pressure); complete = its optimum too.
bool holds_sweep(const h5::File& file);
bool holds_complete_sweep(const h5::File& file);

// Reads the summary; InputError when the file holds no sweep.
// Throws InputError naming the dataset and the shapes unless every per-pose map of /sweep has
// the shape of the file's axes (anterior_deg x lateral_deg by default). read_sweep_summary
// runs it first.
void check_sweep_shapes(const h5::File& file);

// The grid of a sweep file: the axes its `dimensions` attribute names (anterior_deg,
// lateral_deg when absent), each read from /sweep/<motion>. InputError for an unknown motion.
PoseGrid read_sweep_grid(const h5::File& file);

SweepFileSummary read_sweep_summary(const h5::File& file);

// One pose's value of a per-pose float dataset (e.g. "lce_deg", "mean_pressure_mpa"); NaN when
// the dataset or the pose is absent.
double read_sweep_value(const h5::File& file, const std::string& quantity, std::size_t flat_index);

// Every pose's pressure map (poses x m in flat pose order, float32 as stored); empty without
// --fields.
std::vector<float> read_sweep_fields(const h5::File& file);

}  // namespace coxa
