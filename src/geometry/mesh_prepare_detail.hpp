// The parts of prepare_from_meshes (prepare_meshes.cpp) that have one purpose each: the femoral
// head sphere of a mesh (mesh_head_fit.cpp) and the acetabular opening axis with the frame
// checks made from it (acetabular_opening.cpp).
#pragma once
#include <Eigen/Core>
#include <string>

#include "coxa/geometry.hpp"
#include "coxa/mesh.hpp"
#include "coxa/model_types.hpp"
#include "coxa/prepare.hpp"

namespace coxa::detail {

// The sphere of a femoral cartilage layer's articular (outer) side: a first fit to every vertex,
// then a refit to the outermost vertex in each direction, so the layer's bone side does not pull
// the radius inward.
SphereFit fit_cartilage_head(const TriangleMesh& femoral_cartilage);

// The femoral head sphere of a bone surface that may be the whole femur: seeded by the femur's
// vertices within `near_mm` of the acetabular mesh (the head's articular part faces the socket),
// then refitted to the vertices near the sphere. Throws InputError when no femur vertex comes
// within near_mm of the acetabulum.
SphereFit fit_bone_head(const TriangleMesh& femur, const TriangleMesh& acetabulum, double near_mm);

// The axis out of the socket (hip frame, unit): the normal of the plane fitted to the spring
// surface's outer rim (its boundary vertices within 25 degrees of the farthest from the socket's
// bottom), turned to point away from the surface.
Eigen::Vector3d acetabular_opening_axis(const JointSurface& surface);

// Refuses (InputError, exit 3) a model whose anatomy contradicts the frame it was given in:
// whatever the file's axes, the socket opens laterally and inferiorly toward the head, and the
// head lies lateral of the acetabular fossa. The message says which axis looks wrong and what
// to pass (`frame_text` names the options used, e.g. "--side right --mesh-frame lps").
void check_anatomical_frame(const JointSurface& surface, const Eigen::Vector3d& opening_hip,
                            const std::string& frame_text);

// Radiographic inclination and anteversion of the opening axis (Murray 1993), degrees.
double radiographic_inclination_deg(const Eigen::Vector3d& opening_hip);
double radiographic_anteversion_deg(const Eigen::Vector3d& opening_hip);

}  // namespace coxa::detail
