// Taubin's lambda|mu smoothing (Taubin 1995): the fairing that segmentation tools apply when
// they export a surface (3D Slicer's "smoothing", VTK's vtkWindowedSincPolyDataFilter relative),
// which removes the facets of a voxel iso-surface without shrinking it as plain Laplacian
// smoothing would.
#pragma once
#include "coxa/mesh.hpp"

namespace coxa {

// `passes` pairs of steps (lambda = 0.5, mu = -0.53) of the umbrella operator over each vertex's
// edge neighbours; the triangles are unchanged. Boundary vertices move like the others.
void taubin_smooth(TriangleMesh& mesh, int passes);

}  // namespace coxa
