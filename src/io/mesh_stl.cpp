// STL: binary and ASCII reading (with vertex welding) and the binary writer.
#include <Eigen/Geometry>  // cross()
#include <bit>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "io/mesh_formats.hpp"

namespace coxa {
namespace mesh_io {
namespace {

constexpr std::size_t kHeaderBytes = 80;
constexpr std::size_t kPreambleBytes = 84;  // header + uint32 triangle count
constexpr std::size_t kTriangleBytes = 50;  // normal + 3 vertices (12 floats) + uint16

// STL stores every triangle's corners separately; welding turns bitwise-equal positions back
// into shared vertices so the surface has a topology. Open addressing over vertex indices keeps
// a 1M-triangle file to a few flat arrays instead of millions of node allocations.
class VertexWelder {
 public:
  VertexWelder(TriangleMesh& mesh, std::size_t expected_vertices) : mesh_(mesh) {
    std::size_t capacity = 64;
    while (capacity < 2 * expected_vertices) capacity *= 2;
    slots_.assign(capacity, kEmpty);
    mesh_.vertices_mm.reserve(expected_vertices);
  }

  // Index of the vertex at (x, y, z), added if new. The caller has rejected NaN.
  std::int32_t add(const std::filesystem::path& path, double x, double y, double z) {
    // Why + 0.0: it turns -0.0 into +0.0, which are the same position but differ bitwise.
    x += 0.0;
    y += 0.0;
    z += 0.0;
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t slot = hash(x, y, z) & mask;; slot = (slot + 1) & mask) {
      const std::int32_t index = slots_[slot];
      if (index == kEmpty) {
        if (mesh_.vertices_mm.size() >= static_cast<std::size_t>(kMaxVertices)) {
          fail(path, "more than " + std::to_string(kMaxVertices) +
                         " distinct vertices; the mesh is too large to index");
        }
        const auto added = static_cast<std::int32_t>(mesh_.vertices_mm.size());
        mesh_.vertices_mm.emplace_back(x, y, z);
        slots_[slot] = added;
        if (2 * mesh_.vertices_mm.size() > slots_.size()) grow();
        return added;
      }
      const Eigen::Vector3d& v = mesh_.vertices_mm[index];
      if (v.x() == x && v.y() == y && v.z() == z) return index;
    }
  }

 private:
  static constexpr std::int32_t kEmpty = -1;
  static constexpr std::int32_t kMaxVertices = std::numeric_limits<std::int32_t>::max();

  static std::size_t hash(double x, double y, double z) {
    // Why a multiply-xorshift mix: coordinates on a voxel grid share low mantissa bits, so
    // the raw bit patterns would cluster in a power-of-two table.
    std::uint64_t h = std::bit_cast<std::uint64_t>(x);
    h = (h ^ (h >> 29)) * 0xbf58476d1ce4e5b9ULL + std::bit_cast<std::uint64_t>(y);
    h = (h ^ (h >> 31)) * 0x94d049bb133111ebULL + std::bit_cast<std::uint64_t>(z);
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
    return static_cast<std::size_t>(h ^ (h >> 31));
  }

  void grow() {
    slots_.assign(slots_.size() * 2, kEmpty);
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = 0; i < mesh_.vertices_mm.size(); ++i) {
      const Eigen::Vector3d& v = mesh_.vertices_mm[i];
      std::size_t slot = hash(v.x(), v.y(), v.z()) & mask;
      while (slots_[slot] != kEmpty) slot = (slot + 1) & mask;
      slots_[slot] = static_cast<std::int32_t>(i);
    }
  }

  TriangleMesh& mesh_;
  std::vector<std::int32_t> slots_;
};

std::uint32_t load_u32_le(const char* p) {
  std::uint32_t value;
  std::memcpy(&value, p, sizeof value);
  if constexpr (std::endian::native == std::endian::big) value = __builtin_bswap32(value);
  return value;
}

float load_f32_le(const char* p) { return std::bit_cast<float>(load_u32_le(p)); }

void store_u32_le(char* p, std::uint32_t value) {
  if constexpr (std::endian::native == std::endian::big) value = __builtin_bswap32(value);
  std::memcpy(p, &value, sizeof value);
}

void store_f32_le(char* p, double value) {
  store_u32_le(p, std::bit_cast<std::uint32_t>(static_cast<float>(value)));
}

std::string format_point(double x, double y, double z) {
  std::ostringstream out;
  out << "(" << x << ", " << y << ", " << z << ")";
  return out.str();
}

TriangleMesh parse_binary(const std::filesystem::path& path, std::string_view bytes,
                          std::size_t triangle_count) {
  TriangleMesh mesh;
  mesh.triangles.resize(triangle_count);
  // A closed surface has about half as many vertices as triangles.
  VertexWelder welder(mesh, triangle_count / 2 + 3);
  const char* record = bytes.data() + kPreambleBytes;
  for (std::size_t t = 0; t < triangle_count; ++t, record += kTriangleBytes) {
    for (int corner = 0; corner < 3; ++corner) {
      const char* p = record + 12 + 12 * corner;  // the facet normal comes first; ignored
      const double x = load_f32_le(p), y = load_f32_le(p + 4), z = load_f32_le(p + 8);
      if (!all_finite(x, y, z)) {
        fail(path, "binary STL triangle " + std::to_string(t) + " vertex " +
                       std::to_string(corner) + " is " + format_point(x, y, z) +
                       "; expected finite coordinates");
      }
      mesh.triangles[t][corner] = welder.add(path, x, y, z);
    }
  }
  return mesh;
}

bool keyword_is(std::string_view token, std::string_view keyword) {
  if (token.size() != keyword.size()) return false;
  for (std::size_t i = 0; i < token.size(); ++i) {
    // Why case-insensitive: some CAD exporters write "FACET NORMAL" in capitals.
    if (std::tolower(static_cast<unsigned char>(token[i])) != keyword[i]) return false;
  }
  return true;
}

class AsciiStlParser {
 public:
  AsciiStlParser(const std::filesystem::path& path, std::string_view text)
      : path_(path), cursor_(text) {}

  TriangleMesh parse() {
    TriangleMesh mesh;
    VertexWelder welder(mesh, 1024);
    expect("solid");
    cursor_.skip_line();  // the solid's name may contain spaces
    std::vector<std::int32_t> loop;
    for (;;) {
      const std::string_view token = cursor_.next();
      if (keyword_is(token, "endsolid")) {
        cursor_.skip_line();
        if (cursor_.at_end()) break;
        // Why loop: some exporters concatenate several solids into one file.
        expect("solid");
        cursor_.skip_line();
        continue;
      }
      if (!keyword_is(token, "facet")) unexpected(token, "'facet' or 'endsolid'");
      expect("normal");
      for (int i = 0; i < 3; ++i) number("facet normal component");
      expect("outer");
      expect("loop");
      loop.clear();
      std::string_view word = cursor_.next();
      while (keyword_is(word, "vertex")) {
        const double x = number("vertex x"), y = number("vertex y"), z = number("vertex z");
        if (!all_finite(x, y, z)) {
          fail(path_, "ASCII STL vertex at line " + std::to_string(cursor_.line()) + " is " +
                          format_point(x, y, z) + "; expected finite coordinates");
        }
        loop.push_back(welder.add(path_, x, y, z));
        word = cursor_.next();
      }
      if (!keyword_is(word, "endloop")) unexpected(word, "'vertex' or 'endloop'");
      if (loop.size() < 3) {
        fail(path_, "ASCII STL facet ending at line " + std::to_string(cursor_.line()) + " has " +
                        std::to_string(loop.size()) + " vertices; expected at least 3");
      }
      // Non-standard polygon facets are fan-triangulated like PLY and OBJ faces.
      for (std::size_t i = 1; i + 1 < loop.size(); ++i) {
        mesh.triangles.push_back({loop[0], loop[i], loop[i + 1]});
      }
      expect("endfacet");
    }
    return mesh;
  }

 private:
  [[noreturn]] void unexpected(std::string_view token, const std::string& expected) {
    if (token.empty()) {
      fail(path_, "ASCII STL ends at line " + std::to_string(cursor_.line()) +
                      " before 'endsolid' (expected " + expected + "); the file is truncated");
    }
    fail(path_, "ASCII STL has " + quote_token(token) + " at line " +
                    std::to_string(cursor_.line()) + "; expected " + expected);
  }

  void expect(std::string_view keyword) {
    const std::string_view token = cursor_.next();
    if (!keyword_is(token, keyword)) unexpected(token, "'" + std::string(keyword) + "'");
  }

  double number(const char* quantity) {
    const std::string_view token = cursor_.next();
    double value = 0.0;
    if (!parse_double(token, value)) unexpected(token, std::string("a number (") + quantity + ")");
    return value;
  }

  const std::filesystem::path& path_;
  TokenCursor cursor_;
};

// True when the file starts like ASCII STL: "solid" followed by text. Binary files may also
// start with "solid" in their free-form header, but their float records soon contain bytes
// that are not text.
bool looks_ascii(std::string_view bytes) {
  if (bytes.substr(0, 5) != "solid") return false;
  const std::string_view head = bytes.substr(0, 512);
  for (const char c : head) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 && c != '\n' && c != '\r' && c != '\t') return false;
    if (u >= 0x7f) return false;
  }
  return true;
}

}  // namespace

TriangleMesh parse_stl(const std::filesystem::path& path, std::string_view bytes) {
  // Why trust the size first: the count in a binary header fixes the file size exactly, while
  // "solid" at the start proves nothing (many binary writers put it in the header).
  std::uint64_t promised_bytes = 0;
  std::uint32_t promised_triangles = 0;
  if (bytes.size() >= kPreambleBytes) {
    promised_triangles = load_u32_le(bytes.data() + kHeaderBytes);
    promised_bytes = kPreambleBytes + std::uint64_t{kTriangleBytes} * promised_triangles;
    if (promised_bytes == bytes.size()) {
      check_triangle_count(path, promised_triangles);
      return parse_binary(path, bytes, promised_triangles);
    }
  }
  if (looks_ascii(bytes)) return AsciiStlParser(path, bytes).parse();
  if (bytes.size() < kPreambleBytes) {
    fail(path, "the file has " + std::to_string(bytes.size()) +
                   " bytes, fewer than the 84-byte binary STL header, and does not start "
                   "with 'solid' as ASCII STL does; the file is truncated or not STL");
  }
  fail(path, "binary STL header promises " + std::to_string(promised_triangles) + " triangles (" +
                 std::to_string(promised_bytes) + " bytes) but the file has " +
                 std::to_string(bytes.size()) + " bytes; " +
                 (promised_bytes > bytes.size() ? "the file is truncated"
                                                : "the file has trailing data or a wrong count"));
}

}  // namespace mesh_io

void write_stl(const TriangleMesh& mesh, const std::filesystem::path& path) {
  if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw IoError("writing STL '" + path.string() + "': " + std::to_string(mesh.triangles.size()) +
                  " triangles do not fit the 32-bit binary STL count");
  }
  const auto vertex_count = static_cast<std::int64_t>(mesh.vertices_mm.size());
  std::string bytes(mesh_io::kPreambleBytes + mesh_io::kTriangleBytes * mesh.triangles.size(),
                    '\0');
  // Why not "solid ...": a binary header starting with "solid" misleads naive readers.
  constexpr std::string_view header = "binary STL written by coxa";
  std::memcpy(bytes.data(), header.data(), header.size());
  mesh_io::store_u32_le(bytes.data() + mesh_io::kHeaderBytes,
                        static_cast<std::uint32_t>(mesh.triangles.size()));
  char* record = bytes.data() + mesh_io::kPreambleBytes;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t, record += mesh_io::kTriangleBytes) {
    const auto& tri = mesh.triangles[t];
    for (const std::int32_t v : tri) {
      if (v < 0 || v >= vertex_count) {
        throw InputError("writing STL '" + path.string() + "': triangle " + std::to_string(t) +
                         " has vertex index " + std::to_string(v) + "; expected [0, " +
                         std::to_string(vertex_count) + ")");
      }
    }
    const Eigen::Vector3d& a = mesh.vertices_mm[tri[0]];
    const Eigen::Vector3d& b = mesh.vertices_mm[tri[1]];
    const Eigen::Vector3d& c = mesh.vertices_mm[tri[2]];
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    const double length = cross.norm();
    // A degenerate triangle gets a zero normal, which STL readers take as "compute it".
    const Eigen::Vector3d normal =
        length > 0.0 ? Eigen::Vector3d(cross / length) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d* values[4] = {&normal, &a, &b, &c};
    for (int i = 0; i < 4; ++i) {
      for (int k = 0; k < 3; ++k) mesh_io::store_f32_le(record + 12 * i + 4 * k, (*values[i])[k]);
    }
    // The trailing 2-byte attribute count stays zero.
  }

  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw IoError("writing STL '" + path.string() +
                  "': cannot open the file for writing: " + std::strerror(errno));
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    throw IoError("writing STL '" + path.string() + "': writing " + std::to_string(bytes.size()) +
                  " bytes failed (disk full or file system error?)");
  }
}

}  // namespace coxa
