// Wavefront OBJ reading: `v` positions and `f` faces only; every other record (vt, vn, g, o,
// s, usemtl, mtllib, l, ...) is ignored because a contact surface needs neither.
#include <limits>
#include <sstream>
#include <vector>

#include "io/mesh_formats.hpp"

namespace coxa::mesh_io {
namespace {

// A face line's vertex reference may be "a", "a/b", "a/b/c" or "a//c"; only "a" matters.
std::string_view position_part(std::string_view ref) { return ref.substr(0, ref.find('/')); }

}  // namespace

TriangleMesh parse_obj(const std::filesystem::path& path, std::string_view bytes) {
  TriangleMesh mesh;
  std::vector<std::int32_t> polygon;
  // Positive indices may legally point past the vertices read so far, so their range check
  // waits for the end of the file; the largest one and its line are enough for the message.
  std::int64_t max_index = -1;
  std::size_t max_index_line = 0;

  std::size_t pos = 0;
  for (std::size_t line_number = 1; pos < bytes.size(); ++line_number) {
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) end = bytes.size();
    std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    line = line.substr(0, line.find('#'));

    TokenCursor cursor(line);
    const std::string_view keyword = cursor.next();
    const auto where = [&] { return "OBJ line " + std::to_string(line_number); };
    if (keyword == "v") {
      double xyz[3];
      for (double& value : xyz) {
        const std::string_view token = cursor.next();
        if (!parse_double(token, value)) {
          fail(path, where() + ": vertex coordinate " + quote_token(token) +
                         "; expected 3 numbers after 'v'");
        }
      }
      if (!all_finite(xyz[0], xyz[1], xyz[2])) {
        std::ostringstream msg;
        msg << where() << ": vertex " << mesh.vertices_mm.size() << " is (" << xyz[0] << ", "
            << xyz[1] << ", " << xyz[2] << "); expected finite coordinates";
        fail(path, msg.str());
      }
      // Extra values (a w weight or per-vertex colour) are ignored.
      mesh.vertices_mm.emplace_back(xyz[0], xyz[1], xyz[2]);
    } else if (keyword == "f") {
      polygon.clear();
      const auto defined = static_cast<std::int64_t>(mesh.vertices_mm.size());
      for (std::string_view ref = cursor.next(); !ref.empty(); ref = cursor.next()) {
        std::int64_t index = 0;
        if (!parse_int(position_part(ref), index) || index == 0) {
          fail(path, where() + ": face vertex " + quote_token(ref) +
                         "; expected a non-zero vertex number (forms a, a/b, a/b/c, a//c)");
        }
        // Negative numbers count back from the last vertex defined so far (-1 is the last).
        const std::int64_t zero_based = index > 0 ? index - 1 : defined + index;
        if (zero_based < 0 || zero_based >= std::numeric_limits<std::int32_t>::max()) {
          fail(path, where() + ": face vertex " + quote_token(ref) + " is out of range; " +
                         std::to_string(defined) + " vertices are defined before it");
        }
        if (zero_based > max_index) {
          max_index = zero_based;
          max_index_line = line_number;
        }
        polygon.push_back(static_cast<std::int32_t>(zero_based));
      }
      if (polygon.size() < 3) {
        fail(path, where() + ": face has " + std::to_string(polygon.size()) +
                       " vertices; expected at least 3");
      }
      for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
        mesh.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
      }
    }
  }

  if (max_index >= static_cast<std::int64_t>(mesh.vertices_mm.size())) {
    fail(path, "OBJ line " + std::to_string(max_index_line) + ": face vertex " +
                   std::to_string(max_index + 1) + " is out of range; the file defines " +
                   std::to_string(mesh.vertices_mm.size()) + " vertices");
  }
  return mesh;
}

}  // namespace coxa::mesh_io
