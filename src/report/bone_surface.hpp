// Bone surfaces for the 3-D view and ParaView: the boundary faces of one label of the
// segmentation on a coarsened grid (blocks of f^3 voxels), lightly smoothed, in the hip frame.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "coxa/mesh.hpp"
#include "coxa/volume.hpp"

namespace coxa::report {

struct TriangleMesh {
  std::string name;
  std::vector<Eigen::Vector3d> vertices;             // hip frame, mm
  std::vector<std::array<std::int32_t, 3>> triangles;  // counter-clockwise seen from outside
};

// The surface of the voxels labelled `label` (a block counts as inside when at least a quarter
// of its voxels carry the label). `patient_to_hip` maps LPS mm to hip-frame mm.
TriangleMesh label_surface(const LabelVolume& labels, std::uint8_t label, int block,
                           const Eigen::Matrix4d& patient_to_hip, int smoothing_passes = 16);

// The block size that keeps a volume's surfaces modest: the longest axis in about
// `target_cells` blocks.
int block_for(const LabelVolume& labels, int target_cells = 90);

// The triangles of a model's pelvis surface (hip frame) whose `moves` flag equals `on_fragment`
// (Fragment::pelvis_triangle_moves): a model from meshes draws these instead of label surfaces.
TriangleMesh pelvis_surface_part(const coxa::TriangleMesh& pelvis, const std::vector<std::uint8_t>& moves,
                                 bool on_fragment, const std::string& name);

// The same triangles once more in the opposite winding, for views that cull back faces: a
// mesh's winding is whatever its file had, and an open surface (a cartilage cap) is seen from
// both sides.
TriangleMesh two_sided(const TriangleMesh& m);

// The femoral head sphere of radius `radius_mm` about the hip-frame origin.
TriangleMesh head_sphere(double radius_mm);

}  // namespace coxa::report
