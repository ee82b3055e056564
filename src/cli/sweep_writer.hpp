// The /sweep group of sweep.h5 (interface.md "HDF5 layout"), written chunk by chunk as the
// sweep streams so memory stays bounded by one chunk (plus a few numbers per pose for the
// optimum). Datasets are created up front at their final (na, nl[, m]) shape and filled by
// hyperslabs in pose order.
#pragma once
#include <cstdint>
#include <vector>

#include "coxa/contact_solver.hpp"
#include "coxa/coverage.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/optimum.hpp"
#include "coxa/sweep.hpp"

namespace coxa::cli {

class SweepWriter {
 public:
  // Creates /sweep/anterior_deg, /sweep/lateral_deg and the empty (na, nl) datasets; with
  // `fields`, /sweep/pressure_mpa (na, nl, triangles) float32, chunked and deflated.
  SweepWriter(h5::File& file, std::vector<double> anterior_deg, std::vector<double> lateral_deg,
              std::size_t triangles, bool fields);

  // Writes one chunk of the sweep (chunks must arrive in pose order, as run_sweep_cpu gives).
  void write_chunk(const SweepChunk& chunk);

  // After the last chunk: /sweep/optimum, /sweep/baseline, /sweep/low_pressure_zone; returns
  // the zone (na x nl, anterior-major).
  std::vector<std::uint8_t> write_result(const SweepOptimum& optimum, const ContactResult& baseline,
                    const Coverage& baseline_coverage, double zone_margin_pct);

  std::size_t poses() const { return anterior_.size() * lateral_.size(); }
  std::size_t poses_written() const { return written_; }
  std::size_t failed_poses() const { return failed_; }
  // Everything find_optimum needs (the flat per-pose arrays kept for it).
  OptimumSearch optimum_search(std::optional<double> lce_deg_max) const;

 private:
  h5::File& file_;
  std::vector<double> anterior_, lateral_;
  std::size_t triangles_ = 0;
  bool fields_ = false;
  std::size_t written_ = 0, failed_ = 0;
  std::vector<double> peak_, lce_;
  std::vector<std::int32_t> status_;
};

}  // namespace coxa::cli
