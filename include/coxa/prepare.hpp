// Building a JointModel from segmented surfaces (README.md: `coxa prepare --acetabulum`).
#pragma once
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>

#include "coxa/config.hpp"
#include "coxa/model_types.hpp"
#include "coxa/mesh.hpp"

namespace coxa {

// The frame the mesh files are written in. DICOM patient coordinates are LPS (+x left,
// +y posterior, +z superior); many surface tools write RAS (+x right, +y anterior).
enum class MeshFrame { lps, ras };
MeshFrame mesh_frame_from_string(const std::string& text);

// What the meshes are (docs/physics.md, "Models from meshes"). cartilage: closed cartilage
// layers (bone side, articular side and rim), as MRI-based segmentations give; the spring runs
// from the acetabular layer's bone side to the femoral layer's bone side. bone: subchondral
// bone surfaces (a pelvis or acetabulum and a femur or femoral head), as CT segmentations give;
// the spring is the bone-to-bone distance.
enum class MeshKind { cartilage, bone };
MeshKind mesh_kind_from_string(const std::string& text);  // "cartilage" | "bone", else ConfigError
std::string to_string(MeshKind kind);

struct HeadSphere {
  Eigen::Vector3d center_mm;  // in the mesh frame
  double radius_mm;
};

struct MeshPrepareInput {
  TriangleMesh acetabulum;                  // in the mesh frame
  std::optional<TriangleMesh> femoral_head; // either a mesh ...
  std::optional<HeadSphere> head_sphere;    // ... or a sphere
  Side side = Side::right;
  MeshFrame frame = MeshFrame::lps;
  MeshKind kind = MeshKind::bone;           // a single surface per bone (the analytic hip's)
  std::string description;                  // file names, for provenance
};

// What prepare did, for the log and --json.
struct PrepareReport {
  std::size_t input_triangles = 0;
  std::size_t hidden_from_head = 0;    // on the far side of a shell (bone side)
  std::size_t oblique = 0;             // normal too far from the direction to the head centre
  std::size_t no_head_below = 0;       // no femoral head surface along the normal
  std::size_t gap_out_of_range = 0;    // bone: h <= 0 or > max_gap_mm; cartilage: the
                                       // articular gap > max_gap_mm, or an overlap deeper than
                                       // the acetabular layer
  std::size_t no_bone_side = 0;        // cartilage: no acetabular bone side behind the triangle
  std::size_t springs = 0;             // triangles kept as springs
  double head_fit_rms_mm = 0;
  double thickness_min_mm = 0, thickness_median_mm = 0, thickness_max_mm = 0;
  // cartilage: medians of the articular gap g (< 0: overlap) and of each layer's thickness.
  double gap_median_mm = 0, acetabular_layer_median_mm = 0, femoral_layer_median_mm = 0;
  double overlap_area_pct = 0;         // cartilage: share of the spring area where g < 0
  double inclination_deg = 0, anteversion_deg = 0;  // radiographic, of the opening axis
};

// Turns the acetabular surface into springs: keeps the side facing the femoral head (a closed
// cartilage shell's articular side), orients each normal toward the head whatever the file's
// winding, measures each spring's length h bone to bone along that normal (bone: the gap to the
// femoral surface; cartilage: acetabular layer + articular gap + femoral layer, the gap kept in
// initial_gap_mm), and expresses everything in the hip frame (physics.md section 6). The
// acetabular mesh is kept in the model (pelvis_surface_mm, within pelvis_surface_radius_mm of
// the head) for coverage and the osteotomy. Throws InputError (exit 3) if no triangle survives,
// the inputs are implausible, or the anatomy contradicts --side and --mesh-frame (the socket
// must open laterally and inferiorly, the head lie lateral of the fossa).
inline constexpr double pelvis_surface_radius_mm = 80.0;
JointModel prepare_from_meshes(const MeshPrepareInput& input, const JointSurfaceConfig& config,
                               PrepareReport* report = nullptr);

// The hip-frame -> patient (LPS) map for a head centre in LPS: axes lateral, anterior,
// superior from the patient axes; a left hip is mirrored (det -1).
Eigen::Matrix4d hip_frame_from_patient_axes(const Eigen::Vector3d& head_center_lps, Side side);

// The analytic hip of the demo and the tests: an acetabular cap (radius, half-angle) whose
// pole is tilted `tilt_deg` from superior toward medial, around a spherical head; written in
// LPS for a right hip with the head centre at the origin.
struct AnalyticHip {
  double socket_radius_mm = 26.0;
  double head_radius_mm = 22.5;
  double half_angle_deg = 85.0;
  double tilt_deg = 55.0;
  int rings = 40;
};
MeshPrepareInput analytic_hip_input(const AnalyticHip& hip);

}  // namespace coxa
