// Measures of a triangle mesh that check a surface: area, enclosed volume, closedness.
#pragma once
#include <cstddef>

#include "coxa/mesh.hpp"

namespace coxa {

// Total area, mm^2.
double mesh_area_mm2(const TriangleMesh& mesh);
// Enclosed volume by the divergence theorem, mm^3: positive for a closed surface wound
// outward (counter-clockwise seen from outside), negative for an inward one.
double mesh_enclosed_volume_mm3(const TriangleMesh& mesh);
// Edges not shared by exactly two triangles that traverse them in opposite directions: 0 for
// a closed, consistently oriented surface.
std::size_t mesh_bad_edge_count(const TriangleMesh& mesh);

}  // namespace coxa
