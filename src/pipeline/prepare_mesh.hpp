// The "prepare from segmented surfaces" use case (`coxa prepare --acetabulum MESH ...`): read
// the acetabular mesh and the femoral head (a mesh, or a sphere given by its centre and
// radius), build the joint model and write model.h5 (temp name, renamed when complete).
#pragma once
#include <string>

#include "coxa/config.hpp"
#include "io/json_writer.hpp"

namespace coxa::pipeline {

struct MeshPrepareRequest {
  std::string acetabulum, femoral_head;  // mesh files (STL, PLY, OBJ)
  std::string head_sphere;               // "X,Y,Z,R" in mm, instead of femoral_head
  std::string side = "right", mesh_frame = "lps", out;
  std::string mesh_kind;                 // "cartilage" | "bone"; required (no default guess)
};

// Writes the model; returns the summary that `--json` prints. Throws ConfigError for a
// malformed request (both or neither head given, a bad --head-sphere), InputError, IoError.
JsonObject prepare_mesh(const MeshPrepareRequest& request, const Config& config);

}  // namespace coxa::pipeline
