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
  std::string description;                  // file names, for provenance
};

// What prepare did, for the log and --json.
struct PrepareReport {
  std::size_t input_triangles = 0;
  std::size_t hidden_from_head = 0;    // on the far side of a shell (bone side)
  std::size_t oblique = 0;             // normal too far from the direction to the head centre
  std::size_t no_head_below = 0;       // no femoral head surface along the normal
  std::size_t gap_out_of_range = 0;    // gap <= 0 or > max_gap_mm
  std::size_t springs = 0;             // triangles kept as springs
  double head_fit_rms_mm = 0;
  double thickness_min_mm = 0, thickness_median_mm = 0, thickness_max_mm = 0;
  double opening_lateral_component = 0;  // mean spring normal . lateral axis (> 0 expected)
};

// Turns the acetabular surface into springs: keeps the side facing the femoral head (a closed
// cartilage shell's articular side), orients each normal toward the head whatever the file's
// winding, measures each triangle's thickness as its gap to the femoral head along that
// normal, and expresses everything in the hip frame (physics.md section 6). Throws InputError
// (exit 3) if no triangle survives or the inputs are implausible.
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
