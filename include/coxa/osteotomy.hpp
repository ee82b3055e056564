// The virtual periacetabular osteotomy (physics.md section 6): cut the pelvis, and move the
// acetabular fragment with its joint surface by a pose (rotation about the cut centre).
//
// Hip frame throughout (x lateral, y anterior, z superior, origin at the femoral head centre).
// Pose angles: "lateral" +theta turns the fragment about the anterior-posterior axis so its
// lateral rim moves down and out over the head (lateral CE angle up by about theta);
// "anterior" +theta turns it about the medial-lateral axis so its anterior rim moves over the
// head (anterior CE angle up). Composition: anterior first, then lateral, then axial, all about
// the fixed hip axes through the cut centre: R = R_z(axial) R_y(lateral) R_x(-anterior).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "coxa/config.hpp"
#include "coxa/coverage.hpp"
#include "coxa/model_types.hpp"
#include "coxa/volume.hpp"

namespace coxa {

enum class CutShape { sphere, plane, cylinder };

struct Cut {
  CutShape shape = CutShape::sphere;
  Eigen::Vector3d center_mm{0, 0, 0};  // hip frame: sphere centre / point on the plane / on the axis
  double radius_mm = 40.0;             // sphere and cylinder radius
  // Plane: unit normal pointing AWAY from the fragment (the fragment is where
  // (p - center) . axis < 0). Cylinder: unit axis direction.
  Eigen::Vector3d axis{-1, 0, 0};
  // True when the hip-frame point lies on the fragment's side of the cut.
  bool inside(const Eigen::Vector3d& p_hip) const;
};

// The cut of the config for this model: centre "acetabulum" = the model's acetabular sphere
// centre (the head centre for a model built from meshes). The plane's normal is medial
// (-x): the fragment is the lateral side. Throws ConfigError for an unknown shape.
Cut cut_from_config(const OsteotomyConfig& config, const JointModel& model);

inline constexpr std::uint8_t label_fragment = 3;  // in a LabelVolume after cut_fragment

struct Fragment {
  Cut cut;
  std::vector<std::uint8_t> triangle_moves;  // per joint-surface triangle: 1 = on the fragment
  std::int64_t voxels = 0;                   // fragment voxels (0 when no label volume)
  // Per triangle of model.pelvis_surface_mm: 1 = on the fragment; empty when the model has no
  // pelvis surface (a CT model, whose fragment is the relabelled voxels).
  std::vector<std::uint8_t> pelvis_triangle_moves;
};

// The fragment: the joint-surface triangles inside the cut; (when `labels` is given) the
// pelvis voxels inside the cut that are connected to the acetabulum, relabelled
// label_fragment; and (when the model has a pelvis surface, a model from meshes) the
// pelvis-surface triangles inside the cut connected through shared edges inside the cut to
// the acetabular part of the surface: the triangles first hit by the rays from the head centre
// through the fragment's joint-surface triangles (the mesh counterpart of the voxels just
// behind the joint surface that seed the voxel fill). A triangle is inside the cut when its
// centroid is, as for the joint surface. Throws InputError when the cut misses the acetabulum
// (no joint-surface triangle inside it), or leaves no fragment voxel, or no pelvis-surface
// triangle on the fragment.
Fragment cut_fragment(const JointModel& model, LabelVolume* labels, const Cut& cut);


// Thickness of triangle e of `model` when its centroid has moved to `moved_centroid`: the
// measured thickness plus the change of its distance from the femoral head centre (or the gap
// to the head sphere when the model has no measured thickness).
double moved_thickness(const JointModel& model, std::size_t e, const Eigen::Vector3d& moved_centroid,
                       const JointSurfaceConfig& config);

// The longest spring triangle e may have at a pose and still be on the femoral articular
// surface: max_gap_mm, plus its cartilage (thickness - initial gap) when the model comes from
// cartilage layers - there max_gap_mm bounds the articular gap, not the bone-to-bone length.
double spring_length_limit_mm(const JointModel& model, std::size_t e, const JointSurfaceConfig& config);

// Whether triangle e, moved to centroid c with normal n, still faces the femoral head: its
// normal within max_normal_angle_deg of the direction to the head centre, or no further from
// it than in the unmoved model.
bool still_faces_head(const JointModel& model, std::size_t e, const Eigen::Vector3d& c,
                      const Eigen::Vector3d& n, const JointSurfaceConfig& config);

// The rotation of a pose, hip frame (see the composition above).
Eigen::Matrix3d pose_rotation(const Pose& pose);

// The joint model after the fragment is moved by `pose` (the direct, general path): fragment
// triangles move rigidly (v' = o + R (v - o) + t), normals turn with them, and the thickness
// becomes the measured thickness plus the change of the triangle's distance from the head
// centre (so the unmoved pose is the model itself); triangles whose thickness leaves
// (0, max_gap_mm], or whose normal turns more than max_normal_angle_deg from the direction to
// the head centre, leave the femoral articular surface and drop out. `kept` (optional) receives, per original triangle, whether it is in the result.
JointModel posed_model(const JointModel& model, const Fragment& fragment, const Pose& pose,
                       const JointSurfaceConfig& config, std::vector<std::uint8_t>* kept = nullptr);

}  // namespace coxa
