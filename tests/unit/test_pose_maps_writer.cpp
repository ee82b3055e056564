// PoseMapsWriter (src/io/pose_maps_writer.hpp): the per-pose maps of a sweep file written in HDF5
// chunks, each chunk once. On seeded random grids (1-D to 4-D, rows shorter and longer than a
// chunk, a last axis of 9,000 values, over 8,192, so one row is a chunk) fed in sweep chunks of
// random sizes: every value reads back at its flat index, and the number of hyperslab writes is
// the number of HDF5 chunks times the maps.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "io/pose_maps_writer.hpp"
#include "io/sweep_file.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

std::vector<double> values(std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<double>(i);
  return v;
}

// The HDF5 chunks of the maps, counted from sweep_storage's chunk shape and the grid's shape.
std::size_t hdf5_chunks(const PoseGrid& g) {
  const std::vector<h5::hsize> dims = sweep_dims(g), chunk = sweep_storage(g).chunk;
  std::size_t n = 1;
  for (std::size_t i = 0; i < dims.size(); ++i) n *= (dims[i] + chunk[i] - 1) / chunk[i];
  return n;
}

void expect_round_trip(const PoseGrid& grid, std::mt19937& rng, const std::string& what) {
  const std::filesystem::path path = test::scratch_dir("pose-maps") / "maps.h5";
  const std::size_t n = grid.pose_count();
  std::size_t slabs = 0;
  {
    h5::File file = h5::File::create(path);
    const std::vector<h5::hsize> dims = sweep_dims(grid);
    file.create_f64("/peak", dims, "MPa", sweep_storage(grid));
    file.create_i32("/status", dims, "", sweep_storage(grid));
    PoseMapsWriter maps(file, grid);
    const std::size_t peak = maps.add_f64("/peak"), status = maps.add_i32("/status");
    std::uniform_int_distribution<std::size_t> chunk(1, 3000);
    std::size_t next = 0;
    while (next < n) {
      const std::size_t count = std::min(chunk(rng), n - next);
      for (std::size_t i = next; i < next + count; ++i) {
        maps.push(peak, 0.5 * static_cast<double>(i));
        maps.push(status, static_cast<std::int32_t>(i % 7));
      }
      maps.commit(count);
      next += count;
    }
    EXPECT_EQ(maps.poses_committed(), n) << what;
    slabs = maps.slabs_written();
    file.close();
  }
  // Each HDF5 chunk of each of the two maps was written once, whole.
  EXPECT_EQ(slabs, 2 * hdf5_chunks(grid)) << what;
  const h5::File f = h5::File::open_read(path);
  const auto peak = f.read_f64("/peak");
  const auto status = f.read_i32("/status");
  EXPECT_EQ(peak.dims, sweep_dims(grid)) << what;
  ASSERT_EQ(peak.data.size(), n) << what;
  ASSERT_EQ(status.data.size(), n) << what;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(peak.data[i], 0.5 * static_cast<double>(i)) << what << ", pose " << i;
    ASSERT_EQ(status.data[i], static_cast<std::int32_t>(i % 7)) << what << ", pose " << i;
  }
}

TEST(PoseMapsWriter, EveryValueReadsBackAndEveryChunkIsWrittenOnce) {
  std::mt19937 rng(20261225);
  const Motion motions[] = {Motion::anterior_deg, Motion::lateral_deg, Motion::axial_deg, Motion::medial_mm};
  for (int trial = 0; trial < 12; ++trial) {
    const std::size_t rank = 1 + static_cast<std::size_t>(trial % 4);
    std::vector<GridAxis> axes;
    for (std::size_t i = 0; i < rank; ++i)
      axes.push_back({motions[i], values(1 + rng() % (rank == 1 ? 20000 : rank == 2 ? 300 : 40))});
    const PoseGrid grid(axes);
    expect_round_trip(grid, rng, "trial " + std::to_string(trial) + ", " + grid.dimensions_text());
  }
  // A last axis longer than a chunk's 8,192 values: one row per chunk.
  const PoseGrid wide({{Motion::anterior_deg, values(3)}, {Motion::lateral_deg, values(9000)}});
  expect_round_trip(wide, rng, "3 x 9000");
}

// A commit whose maps hold different numbers of poses is a bug in the caller: refused.
TEST(PoseMapsWriter, RefusesMapsOfDifferentLengths) {
  const std::filesystem::path path = test::scratch_dir("pose-maps-bad") / "maps.h5";
  h5::File file = h5::File::create(path);
  const PoseGrid grid({{Motion::anterior_deg, values(4)}, {Motion::lateral_deg, values(5)}});
  file.create_f64("/a", sweep_dims(grid), "1", sweep_storage(grid));
  file.create_f64("/b", sweep_dims(grid), "1", sweep_storage(grid));
  PoseMapsWriter maps(file, grid);
  const std::size_t a = maps.add_f64("/a");
  maps.add_f64("/b");
  maps.push(a, 1.0);
  EXPECT_THROW(maps.commit(1), IoError);
}

}  // namespace
}  // namespace coxa
