// The moved fragment, as a static figure: the bones seen from anterior (an AP view: lateral
// to the left for a right hip, superior up) before the osteotomy and at the optimum — pelvis
// grey, acetabular fragment orange, femur blue — so the head's new cover is visible.
#pragma once
#include <vector>

#include "report/bone_surface.hpp"
#include "report/figure.hpp"
#include "report/report_data.hpp"

namespace coxa::report {

// `before` and `after`: the meshes of each panel (pelvis, fragment, femur) in the hip frame.
Figure fragment_figure(const ReportData& data, const std::vector<const TriangleMesh*>& before,
                       const std::vector<const TriangleMesh*>& after, int width, int height);

}  // namespace coxa::report
