#include "report/fragment_view.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace coxa::report {

namespace {

struct Drawn {
  double depth;
  std::array<Point2, 3> p;
  Rgb colour;
};

Rgb base_colour(const std::string& name) {
  if (name.rfind("fragment", 0) == 0) return Rgb{240, 150, 70};
  if (name == "femur" || name == "femoral_head") return Rgb{140, 160, 210};
  return Rgb{215, 208, 190};
}

}  // namespace

Figure fragment_figure(const ReportData& d, const std::vector<const TriangleMesh*>& before,
                       const std::vector<const TriangleMesh*>& after, int width, int height) {
  Figure fig;
  fig.width = width;
  fig.height = height;
  fig.svg_id = "fragment";
  fig.text(10, 22, "The acetabular fragment, anterior view", 15, "start", 0, true);
  const double extent = std::max(45.0, 2.0 * d.model.head_radius_mm);  // mm about the head centre
  const double top = 62, gap = 44;
  const double panel = std::min(width - 20.0, (height - top - 2 * gap) / 2);
  const double s = panel / (2 * extent);
  const Eigen::Vector3d eye(0, 1, 0), light = Eigen::Vector3d(-0.3, 1.0, 0.5).normalized();
  for (int k = 0; k < 2; ++k) {
    const auto& meshes = k == 0 ? before : after;
    const double ox = 10, oy = top + k * (panel + gap);
    fig.rect(ox, oy, panel, panel, Rgb{250, 250, 250}, Rgb{200, 200, 200}, 1.0);
    std::vector<Drawn> tris;
    for (const TriangleMesh* m : meshes) {
      const Rgb c = base_colour(m->name);
      for (const auto& t : m->triangles) {
        const Eigen::Vector3d a = m->vertices[static_cast<std::size_t>(t[0])],
                              b = m->vertices[static_cast<std::size_t>(t[1])],
                              e = m->vertices[static_cast<std::size_t>(t[2])];
        Eigen::Vector3d n = (b - a).cross(e - a);
        if (n.norm() <= 0) continue;
        n.normalize();
        if (n.dot(eye) <= 0) continue;  // back face of a closed surface
        const Eigen::Vector3d centre = (a + b + e) / 3;
        if (std::abs(centre.x()) > extent || std::abs(centre.z()) > extent) continue;
        const double shade = 0.35 + 0.65 * std::max(0.0, n.dot(light));
        auto to_px = [&](const Eigen::Vector3d& p) {
          return Point2{ox + panel / 2 - p.x() * s, oy + panel / 2 - p.z() * s};  // lateral to the left
        };
        tris.push_back(Drawn{centre.y(), {to_px(a), to_px(b), to_px(e)},
                             Rgb{static_cast<std::uint8_t>(c.r * shade), static_cast<std::uint8_t>(c.g * shade),
                                 static_cast<std::uint8_t>(c.b * shade)}});
      }
    }
    std::sort(tris.begin(), tris.end(), [](const Drawn& a, const Drawn& b) { return a.depth < b.depth; });
    fig.begin_group(k == 0 ? "fragment-before" : "fragment-optimum");
    for (const Drawn& t : tris) {
      Shape sh;
      sh.points.assign(t.p.begin(), t.p.end());
      sh.fill = t.colour;
      fig.shapes.push_back(std::move(sh));
    }
    fig.end_group();
    // Cover the parts of triangles that spill over the panel's edge.
    const Rgb white{255, 255, 255};
    fig.rect(0, oy - gap + 4, width, gap - 4.5, white);
    fig.rect(0, oy + panel + 0.5, width, k == 0 ? gap - 8 : height - oy - panel, white);
    fig.rect(0, oy, ox - 0.5, panel, white);
    fig.rect(ox + panel + 0.5, oy, width - ox - panel, panel, white);
    fig.rect(ox, oy, panel, panel, std::nullopt, Rgb{200, 200, 200}, 1.0);
    const std::string title =
        k == 0 ? std::string("before the osteotomy")
               : d.optimum ? fmt::format("at the optimum: anterior {:g} deg, lateral {:g} deg", d.optimum->pose.anterior_deg,
                                         d.optimum->pose.lateral_deg)
                           : std::string();
    fig.text(ox, oy - 8, title, 12, "start", 0, true);
  }
  fig.text(10, top + 2 * panel + gap + 18, "lateral \u2190  superior \u2191; orange: fragment, blue: femur", 11);
  return fig;
}

}  // namespace coxa::report
