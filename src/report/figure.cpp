#include "report/figure.hpp"

#include "report/pixel_font.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace coxa::report {

void Figure::rect(double x, double y, double w, double h, std::optional<Rgb> fill,
                  std::optional<Rgb> stroke, double stroke_width, const std::string& attributes) {
  Shape s;
  s.points = {{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}};
  s.fill = fill;
  s.stroke = stroke;
  s.stroke_width = stroke_width;
  s.svg_attributes = attributes;
  shapes.push_back(std::move(s));
}

void Figure::line(Point2 a, Point2 b, Rgb stroke, double width) {
  Shape s;
  s.points = {a, b};
  s.stroke = stroke;
  s.stroke_width = width;
  s.closed = false;
  shapes.push_back(std::move(s));
}

void Figure::text(double x, double y, const std::string& s, double size, const std::string& anchor,
                  double rotate_deg, bool bold) {
  texts.push_back(Text{{x, y}, s, size, anchor, rotate_deg, bold, ""});
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

std::string shape_svg(const Shape& s) {
  std::string pts;
  for (const Point2& p : s.points) pts += fmt::format("{:.1f},{:.1f} ", p.x, p.y);
  if (!pts.empty()) pts.pop_back();
  std::string out = fmt::format("<{} points=\"{}\"", s.closed ? "polygon" : "polyline", pts);
  out += fmt::format(" fill=\"{}\"", s.fill && s.closed ? hex(*s.fill) : "none");
  if (s.stroke) {
    out += fmt::format(" stroke=\"{}\" stroke-width=\"{:.2f}\" stroke-linejoin=\"round\"", hex(*s.stroke),
                       s.stroke_width);
    if (s.dashed) out += " stroke-dasharray=\"5,4\"";
  } else if (s.fill) {
    // Filled without an outline: a hairline of the same colour hides seams between cells.
    out += fmt::format(" stroke=\"{}\" stroke-width=\"0.4\"", hex(*s.fill));
  }
  if (!s.svg_attributes.empty()) {
    out += ' ';
    out += s.svg_attributes;
  }
  out += "/>\n";
  return out;
}

}  // namespace

std::string to_svg(const Figure& f) {
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" {}width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
      "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n",
      f.svg_id.empty() ? std::string() : fmt::format("id=\"{}\" ", f.svg_id), f.width, f.height,
      f.width, f.height);
  out += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>\n", f.width,
                     f.height);
  for (std::size_t i = 0; i < f.shapes.size(); ++i) {
    for (const auto& g : f.groups)
      if (g.begin == i && g.end > g.begin) out += fmt::format("<g id=\"{}\">\n", g.id);
    out += shape_svg(f.shapes[i]);
    for (const auto& g : f.groups)
      if (g.end == i + 1 && g.end > g.begin) out += "</g>\n";
  }
  for (const Text& t : f.texts) {
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"{:.1f}\" text-anchor=\"{}\"{}", t.at.x,
                       t.at.y, t.size, t.anchor, t.bold ? " font-weight=\"bold\"" : "");
    if (t.rotate_deg != 0)
      out += fmt::format(" transform=\"rotate({:.1f} {:.1f} {:.1f})\"", t.rotate_deg, t.at.x, t.at.y);
    if (!t.svg_attributes.empty()) {
      out += ' ';
      out += t.svg_attributes;
    }
    out += '>';
    out += xml_escape(t.text);
    out += "</text>\n";
  }
  out += "</svg>\n";
  return out;
}

namespace {

void put(Image& img, int x, int y, const Rgb& c) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  std::uint8_t* p = img.pixels.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) +
                                         static_cast<std::size_t>(x)) * 3;
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

// Fills a convex polygon (pixel centres inside it).
void fill_convex(Image& img, const std::vector<Point2>& pts, const Rgb& c) {
  if (pts.size() < 3) return;
  double y0 = pts[0].y, y1 = pts[0].y;
  for (const auto& p : pts) {
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  const int ya = std::max(0, static_cast<int>(std::ceil(y0 - 0.5)));
  const int yb = std::min(img.height - 1, static_cast<int>(std::floor(y1 - 0.5)));
  for (int y = ya; y <= yb; ++y) {
    const double yc = y + 0.5;
    double xl = 1e300, xr = -1e300;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Point2& a = pts[i];
      const Point2& b = pts[(i + 1) % pts.size()];
      if ((a.y <= yc && b.y > yc) || (b.y <= yc && a.y > yc)) {
        const double x = a.x + (yc - a.y) / (b.y - a.y) * (b.x - a.x);
        xl = std::min(xl, x);
        xr = std::max(xr, x);
      }
    }
    if (xl > xr) continue;
    const int xa = std::max(0, static_cast<int>(std::ceil(xl - 0.5)));
    const int xb = std::min(img.width - 1, static_cast<int>(std::floor(xr - 0.5)));
    for (int x = xa; x <= xb; ++x) put(img, x, y, c);
  }
}

void stroke_segment(Image& img, Point2 a, Point2 b, double width, const Rgb& c) {
  const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
  const double h = std::max(0.5, width / 2);
  if (len < 1e-9) {
    fill_convex(img, {{a.x - h, a.y - h}, {a.x + h, a.y - h}, {a.x + h, a.y + h}, {a.x - h, a.y + h}}, c);
    return;
  }
  const double nx = -dy / len * h, ny = dx / len * h, ex = dx / len * h * 0.5, ey = dy / len * h * 0.5;
  fill_convex(img,
              {{a.x + nx - ex, a.y + ny - ey},
               {b.x + nx + ex, b.y + ny + ey},
               {b.x - nx + ex, b.y - ny + ey},
               {a.x - nx - ex, a.y - ny - ey}},
              c);
}

// Text in the pixel font, black; rotation 0 or -90 deg (reading upward) like the SVG.
void draw_text(Image& img, const Text& t) {
  std::string s;
  for (char c : t.text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x80) s += c;
    else if ((u & 0xC0) == 0xC0) s += ' ';  // a non-ASCII character (UTF-8 lead byte): a space
  }
  const int scale = std::max(1, static_cast<int>(std::lround(t.size / 7.0)));
  const double advance = 4.0 * scale, width = static_cast<double>(s.size()) * advance - scale;
  const double start = t.anchor == "middle" ? -width / 2 : t.anchor == "end" ? -width : 0.0;
  const bool up = std::abs(t.rotate_deg + 90) < 1e-9;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto g = glyph(s[i]);
    for (int r = 0; r < 5; ++r)
      for (int k = 0; k < 3; ++k) {
        if (!(g[static_cast<std::size_t>(r)] & (4 >> k))) continue;
        const double along = start + static_cast<double>(i) * advance + k * scale;
        const double across = (r - 5) * scale;  // rows above the baseline
        const double x = up ? t.at.x + across : t.at.x + along;
        const double y = up ? t.at.y - along - scale : t.at.y + across;
        for (int a = 0; a < scale; ++a)
          for (int b = 0; b < scale; ++b)
            put(img, static_cast<int>(std::lround(x)) + a, static_cast<int>(std::lround(y)) + b, Rgb{0, 0, 0});
      }
  }
}

}  // namespace

Image rasterise(const Figure& f) {
  Image img;
  img.width = f.width;
  img.height = f.height;
  img.channels = 3;
  img.pixels.assign(static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height) * 3, 255);
  for (const Shape& s : f.shapes) {
    if (s.fill && s.closed) fill_convex(img, s.points, *s.fill);
    if (s.stroke) {
      const std::size_t n = s.points.size();
      const std::size_t segments = s.closed ? n : (n ? n - 1 : 0);
      for (std::size_t i = 0; i < segments; ++i) {
        if (s.dashed && i % 2 == 1) continue;
        stroke_segment(img, s.points[i], s.points[(i + 1) % n], s.stroke_width, *s.stroke);
      }
    }
  }
  for (const Text& t : f.texts) draw_text(img, t);
  return img;
}

}  // namespace coxa::report
