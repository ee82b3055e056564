// read_mesh (dispatch by extension), validate_mesh and the helpers all mesh readers share.
#include <Eigen/Geometry>  // cross()
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <limits>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "coxa/mesh_limits.hpp"
#include "io/mesh_formats.hpp"

namespace coxa {
namespace mesh_io {

std::string describe(const std::filesystem::path& path) { return "mesh '" + path.string() + "'"; }

void fail(const std::filesystem::path& path, const std::string& message) {
  throw InputError(describe(path) + ": " + message);
}

std::string read_file_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) {
    fail(path, "the file cannot be accessed: " + ec.message());
  }
  if (!std::filesystem::exists(status)) fail(path, "the file does not exist");
  if (std::filesystem::is_directory(status)) fail(path, "is a directory, expected a mesh file");

  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("the file cannot be opened: ") + std::strerror(errno));
  // Why seek for the size: one allocation and one read keep a 50 MB STL well under a second.
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) fail(path, "the file is unreadable (its size cannot be determined)");
  in.seekg(0, std::ios::beg);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(bytes.data(), size)) {
    fail(path, "the file is unreadable: read " + std::to_string(in.gcount()) + " of " +
                   std::to_string(size) + " bytes");
  }
  return bytes;
}

bool parse_double(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  return result.ec == std::errc() && result.ptr == end;
}

bool parse_int(std::string_view token, std::int64_t& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  return result.ec == std::errc() && result.ptr == end;
}

std::string quote_token(std::string_view token) {
  constexpr std::size_t max_length = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < max_length; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    out += std::isprint(c) ? static_cast<char>(c) : '?';
  }
  if (token.size() > max_length) out += "...";
  return out + "'";
}

void check_triangle_count(const std::filesystem::path& path, std::uint64_t triangles) {
  if (triangles > kMaxMeshTriangles) {
    fail(path, "the mesh has " + std::to_string(triangles) + " triangles; expected at most 2^24 = " +
                   std::to_string(kMaxMeshTriangles) + " (a hip surface has about 10^5 to 10^6)");
  }
}

}  // namespace mesh_io

TriangleMesh read_mesh(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  // Why check the extension before touching the file: a wrong config key is the likelier
  // mistake, and the message should say so even when the file also does not exist.
  if (extension != ".stl" && extension != ".ply" && extension != ".obj") {
    mesh_io::fail(path, "unknown mesh extension '" + path.extension().string() +
                            "'; expected .stl, .ply or .obj");
  }
  const std::string bytes = mesh_io::read_file_bytes(path);
  if (bytes.empty()) mesh_io::fail(path, "the file is empty (0 bytes); expected a mesh");

  TriangleMesh mesh;
  if (extension == ".stl") {
    mesh = mesh_io::parse_stl(path, bytes);
  } else if (extension == ".ply") {
    mesh = mesh_io::parse_ply(path, bytes);
  } else {
    mesh = mesh_io::parse_obj(path, bytes);
  }
  if (mesh.triangles.empty()) mesh_io::fail(path, "the mesh has 0 triangles; expected at least 1");
  mesh_io::check_triangle_count(path, mesh.triangles.size());
  const std::size_t before = mesh.triangles.size();
  const std::size_t removed = remove_duplicate_triangles(mesh, mesh_io::describe(path));
  if (removed > 0) {
    spdlog::warn("{}: removed {} duplicate triangles of {} (the same three vertices twice; each "
                 "would count its area twice)",
                 mesh_io::describe(path), removed, before);
  }
  return mesh;
}

std::size_t remove_duplicate_triangles(TriangleMesh& mesh, const std::string& what) {
  using Corner = std::array<double, 3>;
  using Key = std::array<Corner, 3>;
  const auto corner = [&](std::int32_t v) -> Corner {
    // Indices are checked by validate_mesh; an invalid one here makes its own key.
    if (v < 0 || static_cast<std::size_t>(v) >= mesh.vertices_mm.size())
      return {std::numeric_limits<double>::infinity(), static_cast<double>(v), 0.0};
    const Eigen::Vector3d& p = mesh.vertices_mm[static_cast<std::size_t>(v)];
    return {p.x() + 0.0, p.y() + 0.0, p.z() + 0.0};  // + 0.0: -0 and 0 are one position
  };
  std::vector<std::pair<Key, std::size_t>> keys;
  keys.reserve(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    Key key{corner(mesh.triangles[t][0]), corner(mesh.triangles[t][1]),
            corner(mesh.triangles[t][2])};
    std::sort(key.begin(), key.end());
    keys.emplace_back(key, t);
  }
  // Why sort, not a hash set: exact comparison of positions, O(n log n), no hashing of doubles.
  std::sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    return std::memcmp(&a.first, &b.first, sizeof(Key)) < 0 ||
           (std::memcmp(&a.first, &b.first, sizeof(Key)) == 0 && a.second < b.second);
  });
  std::vector<bool> duplicate(mesh.triangles.size(), false);
  std::size_t removed = 0;
  for (std::size_t n = 1; n < keys.size(); ++n) {
    if (std::memcmp(&keys[n].first, &keys[n - 1].first, sizeof(Key)) == 0) {
      duplicate[keys[n].second] = true;
      ++removed;
    }
  }
  if (removed == 0) return 0;
  const double share = static_cast<double>(removed) / static_cast<double>(mesh.triangles.size());
  if (share > kMaxDuplicateTriangleShare) {
    throw InputError(what + ": " + std::to_string(removed) + " of " +
                     std::to_string(mesh.triangles.size()) + " triangles (" +
                     fmt::format("{:.1f}", 100.0 * share) +
                     " %) duplicate another (the same three vertices); expected at most " +
                     fmt::format("{:.0f}", 100.0 * kMaxDuplicateTriangleShare) +
                     " % (was the surface exported twice?)");
  }
  std::size_t kept = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (!duplicate[t]) mesh.triangles[kept++] = mesh.triangles[t];
  mesh.triangles.resize(kept);
  return removed;
}

namespace {

// Below this a triangle has no usable normal or contact area (see mesh.hpp).
constexpr double kMinTriangleArea_mm2 = 1e-12;

// Repeated indices count as zero area even if rounding would leave a tiny positive value.
double triangle_area(const TriangleMesh& mesh, std::size_t t) {
  const auto& tri = mesh.triangles[t];
  if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) return 0.0;
  const Eigen::Vector3d& a = mesh.vertices_mm[tri[0]];
  return 0.5 * (mesh.vertices_mm[tri[1]] - a).cross(mesh.vertices_mm[tri[2]] - a).norm();
}

[[noreturn]] void invalid(const std::string& what, const std::string& message) {
  throw InputError(what + ": " + message);
}

}  // namespace

void validate_mesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.triangles.empty()) invalid(what, "the mesh has 0 triangles; expected at least 1");

  std::size_t bad_vertices = 0;
  std::size_t first_bad_vertex = 0;
  for (std::size_t i = 0; i < mesh.vertices_mm.size(); ++i) {
    if (!mesh.vertices_mm[i].allFinite() && bad_vertices++ == 0) first_bad_vertex = i;
  }
  if (bad_vertices > 0) {
    std::ostringstream msg;
    const Eigen::Vector3d& v = mesh.vertices_mm[first_bad_vertex];
    msg << bad_vertices << " vertices have non-finite coordinates (first: vertex "
        << first_bad_vertex << " = (" << v.x() << ", " << v.y() << ", " << v.z()
        << ")); expected finite positions in mm";
    invalid(what, msg.str());
  }

  const auto vertex_count = static_cast<std::int64_t>(mesh.vertices_mm.size());
  std::size_t bad_indices = 0;
  std::size_t first_bad_index = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (const std::int32_t v : mesh.triangles[t]) {
      if (v < 0 || v >= vertex_count) {
        if (bad_indices++ == 0) first_bad_index = t;
        break;
      }
    }
  }
  if (bad_indices > 0) {
    const auto& tri = mesh.triangles[first_bad_index];
    invalid(what, std::to_string(bad_indices) + " triangles have vertex indices out of range " +
                      "(first: triangle " + std::to_string(first_bad_index) + " = (" +
                      std::to_string(tri[0]) + ", " + std::to_string(tri[1]) + ", " +
                      std::to_string(tri[2]) + ")); expected indices in [0, " +
                      std::to_string(vertex_count) + ")");
  }

  std::size_t degenerate = 0;
  std::size_t first_degenerate = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (triangle_area(mesh, t) < kMinTriangleArea_mm2 && degenerate++ == 0) first_degenerate = t;
  }
  if (degenerate > 0) {
    const auto& tri = mesh.triangles[first_degenerate];
    std::ostringstream msg;
    msg << degenerate << " degenerate triangles (area < " << kMinTriangleArea_mm2
        << " mm^2); first: triangle " << first_degenerate << " = (" << tri[0] << ", " << tri[1]
        << ", " << tri[2] << ")";
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
      msg << " repeats a vertex index";
    } else {
      msg << " has area " << triangle_area(mesh, first_degenerate) << " mm^2";
    }
    msg << "; expected every triangle to have positive area";
    invalid(what, msg.str());
  }
}

}  // namespace coxa
