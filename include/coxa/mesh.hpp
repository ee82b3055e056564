// Triangle meshes read from segmented surfaces (STL binary/ASCII, PLY ASCII/binary, OBJ).
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace coxa {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices_mm;         // positions in the file's frame, mm
  std::vector<std::array<std::int32_t, 3>> triangles;  // vertex indices, 0-based

  std::size_t vertex_count() const { return vertices_mm.size(); }
  std::size_t triangle_count() const { return triangles.size(); }
};

// Reads a mesh; the format is chosen by extension (.stl, .ply, .obj, case-insensitive) and,
// for .stl, by content (binary or ASCII). STL vertices are welded (exactly equal positions
// become one vertex). Throws InputError naming the file and the defect for: missing or
// unreadable file, unknown extension, empty mesh, truncated data (fewer bytes or records than
// the header promises), non-finite coordinates, indices out of range. Zero-area triangles are
// not an error here (validate_mesh decides).
TriangleMesh read_mesh(const std::filesystem::path& path);

// Checks a mesh for use as a contact surface: at least one triangle, every coordinate finite,
// every index in range, and no degenerate (zero-area, area < 1e-12 mm^2) triangle. Throws
// InputError naming `what` (e.g. "acetabulum mesh 'a.stl'"), the defect and its count.
void validate_mesh(const TriangleMesh& mesh, const std::string& what);

// Writes a binary STL (normals from the winding). Used by tests, the demo and phantoms.
void write_stl(const TriangleMesh& mesh, const std::filesystem::path& path);

}  // namespace coxa
