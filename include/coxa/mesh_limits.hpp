// Limits and consistency rules of meshes read from files (#16): how many triangles a mesh may
// have and what is done with duplicate triangles. read_mesh (src/io/mesh_read.cpp) applies both.
#pragma once
#include <cstddef>
#include <string>

#include "coxa/mesh.hpp"

namespace coxa {

// A mesh with more triangles is refused from its header (binary STL, PLY) or after parsing
// (ASCII STL, OBJ). Why 2^24 (16.8 M): a whole-pelvis surface at CT resolution has ~1 M
// triangles, a 0.1 mm micro-CT surface ~5 M; the binary STL of 2^24 triangles is 800 MB.
constexpr std::size_t kMaxMeshTriangles = std::size_t{1} << 24;

// Duplicate triangles (the same three vertex positions in any order or winding, so also two
// faces lying exactly on each other) double the spring area they stand for: read_mesh removes
// them with a warning naming how many, and refuses the mesh (InputError) when more than this
// share of its triangles are duplicates (a mesh exported twice, not a stray face).
constexpr double kMaxDuplicateTriangleShare = 0.10;

// Removes duplicate triangles (keeps the first of each set) and returns how many were removed.
// Throws InputError naming `what`, the count and the share when it exceeds
// kMaxDuplicateTriangleShare.
std::size_t remove_duplicate_triangles(TriangleMesh& mesh, const std::string& what);

}  // namespace coxa
