// PoseMapsWriter (io/pose_maps_writer.hpp).
#include "io/pose_maps_writer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <utility>

#include "coxa/error.hpp"
#include "io/sweep_file.hpp"

namespace coxa {

PoseMapsWriter::PoseMapsWriter(h5::File& file, PoseGrid grid)
    : file_(file), grid_(std::move(grid)), dims_(sweep_dims(grid_)), chunk_(sweep_storage(grid_).chunk) {}

std::size_t PoseMapsWriter::add_f64(std::string path) {
  maps_.push_back(Map{std::move(path), false, {}, {}});
  return maps_.size() - 1;
}

std::size_t PoseMapsWriter::add_i32(std::string path) {
  maps_.push_back(Map{std::move(path), true, {}, {}});
  return maps_.size() - 1;
}

std::size_t PoseMapsWriter::chunk_end(std::size_t flat) const {
  const std::size_t rank = dims_.size(), n = grid_.pose_count();
  if (rank == 1) return std::min<std::size_t>(flat + chunk_[0], n);
  // sweep_storage's chunks are (1, ..., 1, k, last): k whole rows of one index of the higher axes.
  const std::size_t last = dims_[rank - 1], rows = dims_[rank - 2], k = chunk_[rank - 2];
  const std::size_t band = last * rows, row = (flat % band) / last;
  return (flat / band) * band + std::min(row + k, rows) * last;
}

void PoseMapsWriter::commit(std::size_t count) {
  pending_ += count;
  for (const Map& m : maps_)
    if ((m.integer ? m.i32.size() : m.f64.size()) != pending_)
      throw IoError(fmt::format("sweep writer: map {} holds {} poses, {} expected", m.path,
                                m.integer ? m.i32.size() : m.f64.size(), pending_));
  std::size_t done = 0;  // poses of the buffers written
  const std::size_t rank = dims_.size();
  while (pending_ > done) {
    const std::size_t start = first_ + done, end = chunk_end(start);
    if (end > first_ + pending_) break;  // the chunk is not complete yet
    const std::size_t len = end - start;
    const std::vector<std::size_t> idx = grid_.multi_index(start);
    std::vector<h5::hsize> offset(idx.begin(), idx.end()), extent(rank, 1);
    if (rank == 1) {
      extent[0] = len;
    } else {
      extent[rank - 1] = dims_[rank - 1];
      extent[rank - 2] = len / dims_[rank - 1];
    }
    for (const Map& m : maps_) {
      if (m.integer)
        file_.write_slab(m.path, std::vector<std::int32_t>(m.i32.begin() + static_cast<std::ptrdiff_t>(done),
                                                           m.i32.begin() + static_cast<std::ptrdiff_t>(done + len)),
                         offset, extent);
      else
        file_.write_slab(m.path, std::vector<double>(m.f64.begin() + static_cast<std::ptrdiff_t>(done),
                                                     m.f64.begin() + static_cast<std::ptrdiff_t>(done + len)),
                         offset, extent);
      ++slabs_;
    }
    done += len;
  }
  for (Map& m : maps_) {
    m.f64.erase(m.f64.begin(), m.f64.begin() + static_cast<std::ptrdiff_t>(m.integer ? 0 : done));
    m.i32.erase(m.i32.begin(), m.i32.begin() + static_cast<std::ptrdiff_t>(m.integer ? done : 0));
  }
  first_ += done;
  pending_ -= done;
}

}  // namespace coxa
