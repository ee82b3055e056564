// A figure as a list of 2-D primitives in pixel coordinates (y down), written either as SVG
// (vector, with text) or rasterised to a PNG image (text in coxa's own 3 x 5 pixel font,
// upper case; characters outside it are left blank).
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "report/colormap.hpp"
#include "report/png.hpp"

namespace coxa::report {

struct Point2 {
  double x = 0, y = 0;
};

struct Shape {
  std::vector<Point2> points;
  std::optional<Rgb> fill;          // filled as a convex polygon (raster) / any polygon (SVG)
  std::optional<Rgb> stroke;        // outline
  double stroke_width = 1.0;
  bool closed = true;               // false: an open polyline (stroke only)
  bool dashed = false;
  std::string svg_attributes;       // extra SVG attributes, e.g. id="optimum" data-...="..."
};

struct Text {
  Point2 at;
  std::string text;                 // plain text (escaped on output)
  double size = 12;
  std::string anchor = "start";     // start | middle | end
  double rotate_deg = 0;
  bool bold = false;
  std::string svg_attributes;
};

struct Figure {
  int width = 0, height = 0;
  std::string svg_id;               // id of the <svg> element
  std::vector<Shape> shapes;
  std::vector<Text> texts;
  // Groups: shapes [begin, end) written inside <g id=...>.
  struct Group {
    std::size_t begin = 0, end = 0;
    std::string id;
  };
  std::vector<Group> groups;

  void begin_group(const std::string& id) { groups.push_back(Group{shapes.size(), shapes.size(), id}); }
  void end_group() { groups.back().end = shapes.size(); }
  void rect(double x, double y, double w, double h, std::optional<Rgb> fill,
            std::optional<Rgb> stroke = std::nullopt, double stroke_width = 1.0,
            const std::string& attributes = "");
  void line(Point2 a, Point2 b, Rgb stroke, double width = 1.0);
  void text(double x, double y, const std::string& s, double size = 12,
            const std::string& anchor = "start", double rotate_deg = 0, bool bold = false);
};

std::string xml_escape(const std::string& s);
std::string to_svg(const Figure& figure);
Image rasterise(const Figure& figure);  // white background, RGB

}  // namespace coxa::report
