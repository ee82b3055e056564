// Sub-voxel iso-surfaces of a scalar volume (marching tetrahedra), e.g. a bone surface of a CT
// at a HU threshold, optionally restricted to one label of a mask.
#pragma once
#include <cstdint>

#include "coxa/mesh.hpp"
#include "coxa/volume.hpp"

namespace coxa {

using FloatVolume = Volume<float>;

// Which voxels take part: those whose `mask` value equals `label` (null mask: every voxel).
// The mask must share the field's dims.
struct IsoSurfaceMask {
  const LabelVolume* mask = nullptr;
  std::uint8_t label = 0;
};

// The closed surface {value = iso_value} around the region {value >= iso_value}, in LPS mm
// through the volume geometry (origin, spacing, direction).
//
// - Each cube of 8 voxel centres is split into the 6 tetrahedra of the Kuhn (Freudenthal)
//   triangulation (the same face diagonals in neighbouring cubes, so the pieces join); the
//   field is linear in each tetrahedron, vertices are linearly interpolated along its edges.
// - Voxels outside the volume or the mask count as outside the region, so the surface is
//   closed (every edge shared by two triangles) even where the region touches the volume's
//   border or the mask's: there it closes half way between the last voxel in and the first out.
// - Vertices are welded: one per grid edge; a crossing within 1e-3 of an edge's end becomes
//   that voxel centre's vertex (shared by all its edges), so no sliver triangle arises; the
//   triangles that this collapses, and any of area < 1e-9 mm^2, are dropped.
// - Winding is outward (normals point to decreasing value), in LPS even when `direction`
//   mirrors: the enclosed volume (divergence theorem) is positive.
// Throws InputError if the mask's dims differ from the field's or iso_value is not finite.
// An empty mesh (no voxel at or above iso_value) is a valid answer.
TriangleMesh extract_iso_surface(const FloatVolume& field, double iso_value,
                                 const IsoSurfaceMask& restrict_to = {});

// The same on a CT's HU.
TriangleMesh extract_iso_surface(const HuVolume& ct, double iso_hu,
                                 const IsoSurfaceMask& restrict_to = {});

}  // namespace coxa
