// The report's building blocks: PNG encoder/decoder, colour scale, SVG figures, base64 and the
// bone-surface extraction.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <limits>
#include <map>
#include <regex>

#include "coxa/error.hpp"
#include "report/bone_surface.hpp"
#include "report/colormap.hpp"
#include "report/figure.hpp"
#include "report/heatmap.hpp"
#include "report/html_page.hpp"
#include "report/pixel_font.hpp"
#include "report/png.hpp"

namespace coxa::report {
namespace {

std::uint32_t be32(const std::string& b, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3]));
}

Image gradient(int w, int h, int channels) {
  Image img;
  img.width = w;
  img.height = h;
  img.channels = channels;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) img.pixels.push_back(static_cast<std::uint8_t>((x * 7 + y * 13 + c * 50) & 0xff));
  return img;
}

TEST(ReportPng, ChunksCarryValidCrcsAndTheDataInflatesBack) {
  const Image img = gradient(37, 21, 3);
  const std::string png = encode_png(img);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::size_t at = 8;
  std::vector<std::string> types;
  std::string idat;
  while (at < png.size()) {
    const std::uint32_t len = be32(png, at);
    const std::string type = png.substr(at + 4, 4);
    types.push_back(type);
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(png.data() + at + 4), len + 4);
    EXPECT_EQ(static_cast<std::uint32_t>(crc), be32(png, at + 8 + len)) << type;
    if (type == "IHDR") {
      EXPECT_EQ(be32(png, at + 8), 37u);
      EXPECT_EQ(be32(png, at + 12), 21u);
      EXPECT_EQ(png[at + 16], 8);  // bit depth
      EXPECT_EQ(png[at + 17], 2);  // RGB
    }
    if (type == "IDAT") idat += png.substr(at + 8, len);
    at += 12 + len;
  }
  EXPECT_EQ(types, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));
  // zlib inflates the rows back: a filter byte (0) and the pixels of each row.
  std::string raw(21 * (37 * 3 + 1), '\0');
  uLongf size = raw.size();
  ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &size, reinterpret_cast<const Bytef*>(idat.data()),
                       idat.size()),
            Z_OK);
  ASSERT_EQ(size, raw.size());
  for (int y = 0; y < 21; ++y) {
    EXPECT_EQ(raw[static_cast<std::size_t>(y) * (37 * 3 + 1)], 0);
    EXPECT_EQ(std::memcmp(raw.data() + y * (37 * 3 + 1) + 1, img.pixels.data() + y * 37 * 3, 37 * 3), 0);
  }
}

TEST(ReportPng, DecoderRoundTripsAndRejectsCorruption) {
  for (int channels : {3, 4}) {
    const Image img = gradient(19, 11, channels);
    const Image back = decode_png(encode_png(img));
    EXPECT_EQ(back.width, 19);
    EXPECT_EQ(back.height, 11);
    EXPECT_EQ(back.channels, channels);
    EXPECT_EQ(back.pixels, img.pixels);
  }
  std::string png = encode_png(gradient(5, 5, 3));
  png[png.size() - 20] ^= 0x5a;  // inside IDAT: its CRC no longer matches
  EXPECT_THROW(decode_png(png), InputError);
  EXPECT_THROW(decode_png("not a png"), InputError);
}

TEST(ReportPng, DecoderUndoesEveryRowFilter) {
  // A 3 x 2 RGB image with rows filtered Sub, Up, Average and Paeth by hand.
  const std::vector<std::uint8_t> pixels = {10, 20, 30, 40, 50, 60, 70, 80, 90,
                                            15, 25, 35, 45, 55, 65, 75, 85, 95};
  for (int filter = 1; filter <= 4; ++filter) {
    std::string raw;
    for (int y = 0; y < 2; ++y) {
      raw.push_back(static_cast<char>(filter));
      for (int x = 0; x < 9; ++x) {
        const int v = pixels[static_cast<std::size_t>(y * 9 + x)];
        const int a = x >= 3 ? pixels[static_cast<std::size_t>(y * 9 + x - 3)] : 0;
        const int b = y ? pixels[static_cast<std::size_t>(x)] : 0;
        const int c = y && x >= 3 ? pixels[static_cast<std::size_t>(x - 3)] : 0;
        int pred = 0;
        if (filter == 1) pred = a;
        if (filter == 2) pred = b;
        if (filter == 3) pred = (a + b) / 2;
        if (filter == 4) {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
        }
        raw.push_back(static_cast<char>((v - pred) & 0xff));
      }
    }
    // Reuse the encoder's framing: encode, then swap the IDAT payload.
    std::string packed(compressBound(raw.size()), '\0');
    uLongf n = packed.size();
    ASSERT_EQ(compress(reinterpret_cast<Bytef*>(packed.data()), &n, reinterpret_cast<const Bytef*>(raw.data()), raw.size()), Z_OK);
    packed.resize(n);
    std::string png(std::string("\x89PNG\r\n\x1a\n", 8));
    auto chunk = [&](const std::string& type, const std::string& data) {
      for (int s = 24; s >= 0; s -= 8) png.push_back(static_cast<char>((data.size() >> s) & 0xff));
      const std::string body = type + data;
      png += body;
      const auto crc = static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(body.data()), body.size()));
      for (int s = 24; s >= 0; s -= 8) png.push_back(static_cast<char>((crc >> s) & 0xff));
    };
    chunk("IHDR", std::string("\0\0\0\3\0\0\0\2\x08\x02\0\0\0", 13));
    chunk("IDAT", packed);
    chunk("IEND", "");
    EXPECT_EQ(decode_png(png).pixels, pixels) << "filter " << filter;
  }
}

TEST(ReportColors, ScaleEndsAreTheDataExtremes) {
  EXPECT_EQ(viridis(0.0), (Rgb{68, 1, 84}));
  EXPECT_EQ(viridis(1.0), (Rgb{253, 231, 37}));
  EXPECT_EQ(viridis(-3.0), viridis(0.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> a = {2.5, nan, 0.75, 4.0}, b = {1.0, 3.25};
  const ColorScale s = scale_of({&a, &b});
  EXPECT_EQ(s.min, 0.75);
  EXPECT_EQ(s.max, 4.0);
  EXPECT_EQ(s(0.75), viridis(0.0));
  EXPECT_EQ(s(4.0), viridis(1.0));
  EXPECT_EQ(hex(Rgb{255, 0, 16}), "#ff0010");
}

SweepGrid small_grid() {
  SweepGrid g;
  g.anterior_deg = {0, 10, 20};
  g.lateral_deg = {0, 5, 10, 15};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  g.peak_pressure_mpa = {4.0, 3.5, 3.1, 3.0, 3.6, 2.9, 2.5, 2.6, 3.3, 2.7, 2.55, nan};
  g.low_pressure_zone = {0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0};
  g.zone_margin_pct = 5;
  g.optimum_found = true;
  g.optimum_anterior_deg = 10;
  g.optimum_lateral_deg = 10;
  g.optimum_peak_pressure_mpa = 2.5;
  g.optimum_index = 6;
  return g;
}

std::string attr_of(const std::string& svg, const std::string& element_marker, const std::string& attr) {
  const std::size_t at = svg.find(element_marker);
  if (at == std::string::npos) return "";
  const std::size_t start = svg.rfind('<', at);
  const std::size_t end = svg.find('>', at);
  const std::string el = svg.substr(start, end - start);
  const std::smatch m = [&] {
    std::smatch mm;
    std::regex_search(el, mm, std::regex(attr + "=\"([^\"]*)\""));
    return mm;
  }();
  return m.empty() ? "" : m[1].str();
}

TEST(ReportSvg, HeatMapHasAxesColourBarAtTheDataEndsAndTheOptimum) {
  const SweepGrid g = small_grid();
  const std::string svg = to_svg(heatmap_figure(g, 640, 520));
  EXPECT_EQ(std::stod(attr_of(svg, "class=\"colorbar-min\"", "data-value")), 2.5);
  EXPECT_EQ(std::stod(attr_of(svg, "class=\"colorbar-max\"", "data-value")), 4.0);
  EXPECT_EQ(std::stod(attr_of(svg, "id=\"optimum\"", "data-anterior-deg")), 10.0);
  EXPECT_EQ(std::stod(attr_of(svg, "id=\"optimum\"", "data-lateral-deg")), 10.0);
  for (const char* s : {"lateral rotation (deg)", "anterior rotation (deg)", "peak pressure (MPa)",
                        "id=\"low-pressure-zone\"", "id=\"heatmap-cells\"", ">2.500<", ">4.000<"})
    EXPECT_NE(svg.find(s), std::string::npos) << s;
  // One cell per pose, the failed one grey.
  std::size_t cells = 0;
  for (std::size_t at = svg.find("data-peak-pressure-mpa"); at != std::string::npos;
       at = svg.find("data-peak-pressure-mpa", at + 1))
    ++cells;
  EXPECT_EQ(cells, 13u);  // 12 cells + the optimum marker
  EXPECT_NE(svg.find("fill=\"#969696\""), std::string::npos);
  // The raster version is drawn (not blank) and the optimum is red.
  const Image img = rasterise(heatmap_figure(g, 640, 520));
  std::map<std::uint32_t, int> colours;
  for (std::size_t i = 0; i < img.pixels.size(); i += 3)
    ++colours[(static_cast<std::uint32_t>(img.pixels[i]) << 16) | (img.pixels[i + 1] << 8) | img.pixels[i + 2]];
  EXPECT_GT(colours.size(), 20u);
  EXPECT_GT(colours[(220u << 16) | (20u << 8) | 60u], 10);
}

TEST(ReportSvg, TextIsEscaped) {
  Figure f;
  f.width = f.height = 10;
  f.text(1, 1, "a<b & \"c\"");
  EXPECT_NE(to_svg(f).find("a&lt;b &amp; &quot;c&quot;"), std::string::npos);
}

TEST(ReportHtml, Base64MatchesTheStandardAlphabet) {
  EXPECT_EQ(base64("Man", 3), "TWFu");
  EXPECT_EQ(base64("Ma", 2), "TWE=");
  EXPECT_EQ(base64("M", 1), "TQ==");
  EXPECT_EQ(base64("", 0), "");
}

TEST(ReportBones, LabelSurfaceIsClosedAndInTheHipFrame) {
  LabelVolume v;
  v.geometry.dims = {12, 10, 8};
  v.geometry.spacing_mm = Eigen::Vector3d(1.0, 1.0, 2.0);
  v.geometry.origin_mm = Eigen::Vector3d(100, 0, 0);
  v.data.assign(static_cast<std::size_t>(v.geometry.voxel_count()), 0);
  for (int k = 2; k < 6; ++k)
    for (int j = 3; j < 7; ++j)
      for (int i = 4; i < 8; ++i) v.at(i, j, k) = 1;
  Eigen::Matrix4d to_hip = Eigen::Matrix4d::Identity();
  to_hip(0, 3) = -100;  // LPS x 100 -> hip x 0
  const TriangleMesh m = label_surface(v, 1, 1, to_hip, 0);
  EXPECT_EQ(m.triangles.size(), 2u * (2 * 16 + 2 * 16 + 2 * 16));
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int a = 0; a < 3; ++a) ++directed[{t[a], t[(a + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1);
    EXPECT_EQ(directed.count({e.second, e.first}), 1u);  // closed and consistently wound
  }
  double xmin = 1e9, xmax = -1e9, zmin = 1e9, zmax = -1e9;
  for (const auto& p : m.vertices) {
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    zmin = std::min(zmin, p.z());
    zmax = std::max(zmax, p.z());
  }
  EXPECT_DOUBLE_EQ(xmin, 3.5);
  EXPECT_DOUBLE_EQ(xmax, 7.5);
  EXPECT_DOUBLE_EQ(zmin, 3.0);   // voxel k = 1.5 * 2 mm
  EXPECT_DOUBLE_EQ(zmax, 11.0);  // k = 5.5
  // Outward: the signed volume is positive.
  double vol = 0;
  for (const auto& t : m.triangles)
    vol += m.vertices[static_cast<std::size_t>(t[0])].dot(
               m.vertices[static_cast<std::size_t>(t[1])].cross(m.vertices[static_cast<std::size_t>(t[2])])) / 6;
  EXPECT_NEAR(vol, 4 * 4 * 8, 1e-9);
}

}  // namespace
}  // namespace coxa::report

namespace coxa::report {
namespace {

TEST(ReportFont, RasterTextInksItsGlyphsUprightAndRotated) {
  std::size_t bits = 0;
  for (char c : std::string("10 mpa"))
    for (std::uint8_t row : glyph(c)) bits += static_cast<std::size_t>(__builtin_popcount(row));
  EXPECT_GT(bits, 20u);
  EXPECT_EQ(glyph('a'), glyph('A'));
  EXPECT_EQ(glyph('~'), (std::array<std::uint8_t, 5>{}));
  for (double rotate : {0.0, -90.0}) {
    Figure f;
    f.width = f.height = 120;
    f.text(60, 60, "10 mpa", 14, "middle", rotate);  // 14 px: 2 x 2 pixels a font dot
    const Image img = rasterise(f);
    std::size_t black = 0;
    for (std::size_t i = 0; i < img.pixels.size(); i += 3) black += img.pixels[i] == 0;
    EXPECT_EQ(black, bits * 4) << rotate;
  }
}

}  // namespace
}  // namespace coxa::report
