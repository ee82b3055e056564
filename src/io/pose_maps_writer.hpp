// The per-pose maps of a sweep file (N-D datasets over the pose grid, chunked and deflated by
// sweep_storage) filled in flat pose order a sweep chunk at a time: the values wait here until
// they complete one HDF5 chunk of the maps (whole rows of the last axis: a contiguous run of flat
// indices), which is then written as one hyperslab. So each HDF5 chunk is compressed and written
// once. Writing each sweep chunk's row pieces as they came reopened the dataset per piece, and
// every piece recompressed the HDF5 chunk it fell in: on a 51 x 51 x 21 grid (rows of 21 poses,
// HDF5 chunks of 390 rows) each chunk was compressed 390 times (bench/RESULTS.md).
// Memory: at most one HDF5 chunk (about 8k values) a map, plus the sweep chunk being appended.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "coxa/pose_grid.hpp"
#include "io/hdf5_file.hpp"

namespace coxa {

class PoseMapsWriter {
 public:
  // The maps are created by the caller (sweep_dims, sweep_storage of the same grid).
  PoseMapsWriter(h5::File& file, PoseGrid grid);
  // Adds a float64 or int32 map at `path`; returns its index for push().
  std::size_t add_f64(std::string path);
  std::size_t add_i32(std::string path);
  // The next pose's value of map `map` (a float64 map takes the double, an int32 map the int).
  void push(std::size_t map, double value) { maps_[map].f64.push_back(value); }
  void push(std::size_t map, std::int32_t value) { maps_[map].i32.push_back(value); }
  // `count` more poses were pushed to every map: writes every HDF5 chunk they complete.
  void commit(std::size_t count);
  std::size_t poses_committed() const { return first_ + pending_; }
  std::size_t slabs_written() const { return slabs_; }  // hyperslab writes, all maps together

 private:
  struct Map {
    std::string path;
    bool integer = false;
    std::vector<double> f64;
    std::vector<std::int32_t> i32;
  };
  // One past the last flat index of the HDF5 chunk that starts at `flat`.
  std::size_t chunk_end(std::size_t flat) const;

  h5::File& file_;
  PoseGrid grid_;
  std::vector<h5::hsize> dims_, chunk_;
  std::vector<Map> maps_;
  std::size_t first_ = 0;    // the first pose not yet written
  std::size_t pending_ = 0;  // poses waiting in every map's buffer
  std::size_t slabs_ = 0;
};

}  // namespace coxa
