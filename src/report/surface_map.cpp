#include "report/surface_map.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "report/heatmap.hpp"

namespace coxa::report {

namespace {

constexpr Rgb kBlack{0, 0, 0}, kGrey{190, 190, 190}, kDark{40, 40, 40}, kHead{120, 120, 120};

struct View {
  const char* name;
  const char* axes;
  // screen (u right, v up) and depth (larger = nearer the viewer), hip frame x lateral,
  // y anterior, z superior.
  double (*u)(const Eigen::Vector3d&);
  double (*v)(const Eigen::Vector3d&);
  double (*depth)(const Eigen::Vector3d&);
};

const View kViews[2] = {
    {"lateral view", "anterior \u2192   superior \u2191", [](const Eigen::Vector3d& p) { return p.y(); },
     [](const Eigen::Vector3d& p) { return p.z(); }, [](const Eigen::Vector3d& p) { return p.x(); }},
    {"inferior view", "lateral \u2190   anterior \u2191", [](const Eigen::Vector3d& p) { return -p.x(); },
     [](const Eigen::Vector3d& p) { return p.y(); }, [](const Eigen::Vector3d& p) { return -p.z(); }},
};

std::string fmt_or_dash(double v, const char* spec_unit) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec_unit), v) : std::string("n/a");
}

}  // namespace

double view_extent_mm(const ReportData& d) {
  double r = d.model.head_radius_mm;
  auto grow = [&](const PoseMap& m) {
    for (const auto& t : m.triangles)
      for (const auto& p : t) r = std::max(r, p.cwiseAbs().maxCoeff());
  };
  grow(d.before);
  if (d.optimum) grow(*d.optimum);
  return r * 1.08;
}

Figure pressure_map_figure(const ReportData& d, const PoseMap& m, const ColorScale& scale,
                           double extent_mm, const std::string& svg_id, int width, int height) {
  Figure fig;
  fig.width = width;
  fig.height = height;
  fig.svg_id = svg_id;
  const double top = 60, panel = std::min((width - 150.0) / 2 - 20, height - top - 50.0);
  const double s = panel / (2 * extent_mm);  // px per mm
  fig.text(20, 24,
           fmt::format("Contact pressure on the joint surface, {}{}", m.title,
                       m.pose.anterior_deg != 0 || m.pose.lateral_deg != 0
                           ? fmt::format(" (anterior {:g} deg, lateral {:g} deg)", m.pose.anterior_deg,
                                         m.pose.lateral_deg)
                           : std::string()),
           15, "start", 0, true);
  fig.text(20, 44,
           fmt::format("peak {} MPa, mean {} MPa, contact area {} mm\u00b2;  LCE {}, ACE {}, head coverage {}",
                       fmt_or_dash(m.peak_pressure_mpa, "{:.3f}"), fmt_or_dash(m.mean_pressure_mpa, "{:.3f}"),
                       fmt_or_dash(m.contact_area_mm2, "{:.0f}"), fmt_or_dash(m.coverage.lce_deg, "{:.1f} deg"),
                       fmt_or_dash(m.coverage.ace_deg, "{:.1f} deg"),
                       fmt_or_dash(m.coverage.head_coverage_pct, "{:.0f} %")),
           12);

  // Rim: edges of the original mesh used by one triangle only.
  const auto& tris = d.model.surface.triangles;
  std::map<std::pair<std::int32_t, std::int32_t>, std::pair<int, std::size_t>> edges;
  for (std::size_t e = 0; e < tris.size(); ++e)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = tris[e][k], b = tris[e][(k + 1) % 3];
      auto& slot = edges[{std::min(a, b), std::max(a, b)}];
      ++slot.first;
      slot.second = e * 3 + static_cast<std::size_t>(k);
    }

  for (int vi = 0; vi < 2; ++vi) {
    const View& view = kViews[vi];
    const double ox = 20 + vi * (panel + 40), oy = top;
    auto to_px = [&](const Eigen::Vector3d& p) {
      return Point2{ox + panel / 2 + view.u(p) * s, oy + panel / 2 - view.v(p) * s};
    };
    fig.rect(ox, oy, panel, panel, Rgb{248, 248, 248}, Rgb{200, 200, 200}, 1.0);
    fig.begin_group(fmt::format("{}-{}", svg_id, vi == 0 ? "lateral" : "inferior"));
    // The femoral head's outline (behind the surface).
    Shape head;
    for (int i = 0; i < 48; ++i) {
      const double a = 2 * M_PI * i / 48;
      head.points.push_back({ox + panel / 2 + d.model.head_radius_mm * s * std::cos(a),
                             oy + panel / 2 + d.model.head_radius_mm * s * std::sin(a)});
    }
    head.stroke = kHead;
    head.dashed = true;
    head.stroke_width = 1.2;
    fig.shapes.push_back(head);
    // Triangles, far to near.
    std::vector<std::size_t> order(m.triangles.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<double> depth(order.size());
    for (std::size_t e = 0; e < order.size(); ++e)
      depth[e] = view.depth((m.triangles[e][0] + m.triangles[e][1] + m.triangles[e][2]) / 3.0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return depth[a] < depth[b]; });
    for (std::size_t e : order) {
      Shape t;
      for (const auto& p : m.triangles[e]) t.points.push_back(to_px(p));
      const double v = e < m.pressure_mpa.size() ? m.pressure_mpa[e] : std::nan("");
      t.fill = std::isfinite(v) ? scale(v) : kGrey;
      fig.shapes.push_back(std::move(t));
    }
    // The rim on top.
    for (const auto& [key, use] : edges) {
      if (use.first != 1) continue;
      const std::size_t e = use.second / 3;
      const int k = static_cast<int>(use.second % 3);
      const Point2 a = to_px(m.triangles[e][static_cast<std::size_t>(k)]);
      const Point2 b = to_px(m.triangles[e][static_cast<std::size_t>((k + 1) % 3)]);
      fig.line(a, b, kDark, 1.6);
    }
    fig.end_group();
    fig.text(ox + panel / 2, oy + panel + 18, fmt::format("{} ({})", view.name, view.axes), 12, "middle");
  }
  // Scale bar (10 mm) and the legend, once under both views.
  const double sx = 20, sy = top + panel + 34;
  fig.line({sx, sy}, {sx + 10 * s, sy}, kBlack, 2);
  fig.text(sx + 10 * s + 6, sy + 4, "10 mm", 11);
  fig.text(sx + 10 * s + 60, sy + 4,
           fmt::format("dark line: acetabular rim; dashed: femoral head (r = {:.1f} mm); grey: out of the joint",
                       d.model.head_radius_mm),
           11);
  add_colorbar(fig, scale, width - 110, top, 20, panel, "pressure (MPa)");
  return fig;
}

}  // namespace coxa::report
