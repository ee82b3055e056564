// Duplicate and exactly overlapping triangles (#16 part C): read_mesh removes a few with a
// warning and refuses a mesh in which more than kMaxDuplicateTriangleShare are duplicates, so
// that no face counts its area twice. Checked against the clean mesh (same triangles, same
// area) for STL (welded vertices) and for a mesh whose duplicates have their own vertices.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "coxa/error.hpp"
#include "coxa/geometry.hpp"
#include "coxa/mesh.hpp"
#include "coxa/mesh_limits.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

namespace fs = std::filesystem;

TriangleMesh cap() {
  return make_spherical_cap(Eigen::Vector3d::Zero(), 25, Eigen::Vector3d::UnitZ(), 80, 10);
}

double area_mm2(const TriangleMesh& m) {
  double a = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d& p = m.vertices_mm[t[0]];
    a += 0.5 * (m.vertices_mm[t[1]] - p).cross(m.vertices_mm[t[2]] - p).norm();
  }
  return a;
}

// Appends every `stride`-th triangle again, its corners rotated and, for odd ones, its winding
// reversed (a face lying exactly on another, facing the other way).
TriangleMesh with_duplicates(TriangleMesh m, std::size_t stride, bool own_vertices) {
  const std::size_t n = m.triangles.size();
  for (std::size_t t = 0; t < n; t += stride) {
    auto tri = m.triangles[t];
    std::array<std::int32_t, 3> copy{tri[1], tri[2], tri[0]};
    if ((t / stride) % 2 == 1) std::swap(copy[0], copy[1]);
    if (own_vertices) {
      for (auto& v : copy) {
        m.vertices_mm.push_back(m.vertices_mm[static_cast<std::size_t>(v)]);
        v = static_cast<std::int32_t>(m.vertices_mm.size() - 1);
      }
    }
    m.triangles.push_back(copy);
  }
  return m;
}

TEST(MeshDuplicates, AFewAreRemovedAndTheAreaIsTheCleanMeshs) {
  const TriangleMesh clean = cap();
  ASSERT_GT(clean.triangle_count(), 200u);
  for (const bool own_vertices : {false, true}) {
    SCOPED_TRACE(own_vertices ? "own vertices" : "shared vertices");
    TriangleMesh m = with_duplicates(clean, 20, own_vertices);  // 5 %
    const std::size_t added = m.triangle_count() - clean.triangle_count();
    ASSERT_GT(added, 0u);
    EXPECT_NEAR(area_mm2(m), area_mm2(clean) * (1.0 + double(added) / clean.triangle_count()),
                0.05 * area_mm2(clean));
    EXPECT_EQ(remove_duplicate_triangles(m, "test mesh"), added);
    EXPECT_EQ(m.triangle_count(), clean.triangle_count());
    EXPECT_NEAR(area_mm2(m), area_mm2(clean), 1e-9 * area_mm2(clean));
    // The originals are kept, in order.
    for (std::size_t t = 0; t < clean.triangle_count(); ++t)
      ASSERT_EQ(m.triangles[t], clean.triangles[t]) << t;
    // A second pass finds nothing.
    EXPECT_EQ(remove_duplicate_triangles(m, "test mesh"), 0u);
  }
}

TEST(MeshDuplicates, ReadMeshRemovesThemFromAnStl) {
  const fs::path dir = test::scratch_dir("mesh-duplicates");
  const TriangleMesh clean = cap();
  write_stl(with_duplicates(clean, 25, false), dir / "dup.stl");
  const TriangleMesh read = read_mesh(dir / "dup.stl");
  EXPECT_EQ(read.triangle_count(), clean.triangle_count());
  EXPECT_NEAR(area_mm2(read), area_mm2(clean), 1e-6 * area_mm2(clean));
}

TEST(MeshDuplicates, EveryTriangleTwiceIsRefused) {
  const fs::path dir = test::scratch_dir("mesh-duplicates-all");
  const TriangleMesh clean = cap();
  write_stl(with_duplicates(clean, 1, false), dir / "twice.stl");
  try {
    read_mesh(dir / "twice.stl");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("twice.stl"), std::string::npos) << m;
    EXPECT_NE(m.find(std::to_string(clean.triangle_count()) + " of " +
                     std::to_string(2 * clean.triangle_count()) + " triangles (50.0 %)"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("at most 10 %"), std::string::npos) << m;
  }
  // Just over the share (one in eight added: 11.1 % of the result) is refused too; one in
  // eleven (8.3 %) is not.
  TriangleMesh over = with_duplicates(clean, 8, false);
  EXPECT_THROW(remove_duplicate_triangles(over, "over"), InputError);
  TriangleMesh under = with_duplicates(clean, 11, false);
  EXPECT_NO_THROW(remove_duplicate_triangles(under, "under"));
}

TEST(MeshDuplicates, TriangleCountBeyondTheBoundIsRefusedFromTheHeader) {
  const fs::path dir = test::scratch_dir("mesh-too-many");
  // A binary STL header promising 2^24 + 1 triangles, with the bytes to match would be 800 MB;
  // a PLY header costs nothing.
  const std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
                          "property float x\nproperty float y\nproperty float z\n"
                          "element face 16777217\nproperty list uchar int vertex_indices\n"
                          "end_header\n" + std::string(36, '\0');
  { std::ofstream(dir / "many.ply", std::ios::binary) << ply; }
  try {
    read_mesh(dir / "many.ply");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("16777217 triangles; expected at most 2^24"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace coxa
