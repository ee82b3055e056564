// ParaView files: surfaces.h5 (the meshes and per-triangle pressure) with XDMF 3 descriptions
// beside it — surfaces.xdmf (bones and the joint surface before / at the optimum) and, for a
// sweep with stored fields, sweep_poses.xdmf (a temporal collection: one time step per pose).
// See docs/paraview.md.
#pragma once
#include <filesystem>
#include <vector>

#include "report/bone_surface.hpp"
#include "report/report_data.hpp"

namespace coxa::report {

// Writes dir/surfaces.h5, dir/surfaces.xdmf and (with fields) dir/sweep_poses.xdmf, each
// atomically. Returns the files written.
std::vector<std::filesystem::path> write_paraview(const ReportData& data,
                                                  const std::vector<TriangleMesh>& bones,
                                                  const std::filesystem::path& dir);

}  // namespace coxa::report
