// The pressure distribution on the joint surface as a surgeon looks at it: a lateral view
// (from lateral, looking medially: anterior to the right, superior up) and an inferior view
// (from below: anterior up, lateral to the left), orthographic, painter-sorted. The
// acetabular rim (the joint surface's boundary edges) is drawn dark and the femoral head's
// outline dashed; triangles that left the joint surface at this pose are grey.
#pragma once
#include <string>

#include "report/figure.hpp"
#include "report/report_data.hpp"

namespace coxa::report {

// Half the side of the square (mm, about the head centre) both views show: the same for
// every map of one report so the pictures compare.
double view_extent_mm(const ReportData& data);

Figure pressure_map_figure(const ReportData& data, const PoseMap& map, const ColorScale& scale,
                           double extent_mm, const std::string& svg_id, int width, int height);

}  // namespace coxa::report
