// `coxa report`: figures (SVG + PNG), ParaView files and one self-contained HTML page from a
// sweep.h5 (full report) or an analysis result.h5 (single pose, no heat map). docs/report.md.
#pragma once
#include <filesystem>
#include <optional>
#include <vector>

namespace coxa::report {

struct ReportOptions {
  // A file whose /model/labels give the bone surfaces when the result holds none (a sweep.h5
  // keeps only the joint model; pass the model.h5 it came from).
  std::optional<std::filesystem::path> labels_from;
};

struct ReportFiles {
  std::filesystem::path html;                    // DIR/report.html
  std::vector<std::filesystem::path> figures;    // heatmap / pressure_before / pressure_optimum .svg/.png
  std::vector<std::filesystem::path> paraview;   // surfaces.h5, surfaces.xdmf (+ sweep_poses.xdmf)
  std::vector<std::string> notes;                // what could not be shown
};

// Creates `out_dir` if needed; every file is written under a temporary name and renamed.
ReportFiles write_report(const std::filesystem::path& result_h5, const std::filesystem::path& out_dir,
                         const ReportOptions& options = {});

}  // namespace coxa::report
