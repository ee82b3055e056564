// Mesh reading (STL binary/ASCII, PLY ascii/binary, OBJ), validation and the STL writer.
#include <gtest/gtest.h>

#include <Eigen/Geometry>  // cross()
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "coxa/error.hpp"
#include "coxa/mesh.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

fs::path tmp_path(const std::string& name) {
  const fs::path dir = fs::path(COXA_TEST_TMP_DIR) / "mesh_io";
  fs::create_directories(dir);
  return dir / name;
}

fs::path write_file(const std::string& name, const std::string& content) {
  const fs::path path = tmp_path(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  EXPECT_TRUE(out.good()) << path;
  return path;
}

// Runs `action`, requires an InputError whose message contains every word in `words`.
void expect_input_error(const std::function<void()>& action,
                        const std::vector<std::string>& words) {
  try {
    action();
    ADD_FAILURE() << "expected coxa::InputError, nothing was thrown";
  } catch (const coxa::InputError& e) {
    const std::string message = e.what();
    for (const std::string& word : words) {
      EXPECT_NE(message.find(word), std::string::npos)
          << "message lacks '" << word << "': " << message;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected coxa::InputError, got: " << e.what();
  }
}

void expect_read_error(const fs::path& path, const std::vector<std::string>& words) {
  std::vector<std::string> all = words;
  all.push_back(path.filename().string());  // every message names the file
  expect_input_error([&] { coxa::read_mesh(path); }, all);
}

coxa::TriangleMesh octahedron() {
  coxa::TriangleMesh mesh;
  mesh.vertices_mm = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  // Counter-clockwise seen from outside, so the normals point away from the origin.
  mesh.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                    {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return mesh;
}

coxa::TriangleMesh tetrahedron() {
  coxa::TriangleMesh mesh;
  mesh.vertices_mm = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

using Corner = std::array<double, 3>;
using Face = std::array<Corner, 3>;

// Triangles as position triples, each rotated to start at its smallest corner (keeps the
// winding) and then sorted: equal for meshes that differ only in vertex numbering.
std::vector<Face> canonical_faces(const coxa::TriangleMesh& mesh) {
  std::vector<Face> faces;
  for (const auto& tri : mesh.triangles) {
    Face face;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& v = mesh.vertices_mm.at(tri[k]);
      face[k] = {v.x(), v.y(), v.z()};
    }
    std::rotate(face.begin(), std::min_element(face.begin(), face.end()), face.end());
    faces.push_back(face);
  }
  std::sort(faces.begin(), faces.end());
  return faces;
}

double surface_area(const coxa::TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices_mm[t[0]];
    area += 0.5 * (mesh.vertices_mm[t[1]] - a).cross(mesh.vertices_mm[t[2]] - a).norm();
  }
  return area;
}

// Little- or big-endian binary writer for hand-made STL and PLY bodies.
class Bytes {
 public:
  explicit Bytes(bool big_endian = false) : big_(big_endian) {}
  template <typename T>
  Bytes& put(T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if (big_ != (std::endian::native == std::endian::big)) std::reverse(raw, raw + sizeof(T));
    data.append(raw, sizeof(T));
    return *this;
  }
  Bytes& text(const std::string& s) {
    data += s;
    return *this;
  }
  std::string data;

 private:
  bool big_;
};

std::string binary_stl(const std::string& header80, const std::vector<std::array<float, 9>>& tris,
                       std::uint32_t declared_count) {
  Bytes b;
  std::string header = header80;
  header.resize(80, ' ');
  b.text(header).put<std::uint32_t>(declared_count);
  for (const auto& t : tris) {
    for (int k = 0; k < 3; ++k) b.put<float>(0.0f);  // normal
    for (const float v : t) b.put<float>(v);
    b.put<std::uint16_t>(0);
  }
  return b.data;
}

const char* kAsciiTetra =
    "solid my tetra part\n"
    "  facet normal 0 0 -1\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 0 10 0\n"
    "      vertex 10 0 0\n"
    "    endloop\n"
    "  endfacet\n"
    "  facet normal 0 -1 0\n"
    "    outer loop\n"
    "      vertex -0 0 0\n"  // -0 must weld with 0
    "      vertex 1.0e1 0 0\n"
    "      vertex 0 0 +10\n"
    "    endloop\n"
    "  endfacet\n"
    "  FACET NORMAL -1 0 0\n"
    "    OUTER LOOP\n"
    "      VERTEX 0 0 0\n"
    "      VERTEX 0 0 10\n"
    "      VERTEX 0 10 0\n"
    "    ENDLOOP\n"
    "  ENDFACET\n"
    "  facet normal 0.577 0.577 0.577\r\n"
    "    outer loop\r\n"
    "      vertex 10 0 0\r\n"
    "      vertex 0 10 0\r\n"
    "      vertex 0 0 10\r\n"
    "    endloop\r\n"
    "  endfacet\r\n"
    "endsolid my tetra part\n";

}  // namespace

TEST(MeshIo, StlBinaryRoundTripOctahedron) {
  const coxa::TriangleMesh original = octahedron();
  const fs::path path = tmp_path("octahedron.stl");
  coxa::write_stl(original, path);
  EXPECT_EQ(fs::file_size(path), 84u + 50u * 8u);

  const coxa::TriangleMesh read = coxa::read_mesh(path);
  EXPECT_EQ(read.vertex_count(), 6u);  // 24 stored corners welded back to 6 vertices
  EXPECT_EQ(read.triangle_count(), 8u);
  EXPECT_EQ(canonical_faces(read), canonical_faces(original));
  EXPECT_NO_THROW(coxa::validate_mesh(read, "octahedron"));
}

TEST(MeshIo, StlWriterStoresOutwardUnitNormals) {
  const fs::path path = tmp_path("tetra_normals.stl");
  coxa::write_stl(tetrahedron(), path);
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.size(), 84u + 50u * 4u);
  EXPECT_NE(bytes.substr(0, 5), "solid");  // a binary header must not look like ASCII STL
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  EXPECT_EQ(count, 4u);
  // Triangle 0 = (0, 2, 1) lies in z = 0 and faces -z; triangle 3 is the slanted face.
  float n0[3], n3[3];
  std::memcpy(n0, bytes.data() + 84, 12);
  std::memcpy(n3, bytes.data() + 84 + 150, 12);
  EXPECT_FLOAT_EQ(n0[0], 0.0f);
  EXPECT_FLOAT_EQ(n0[1], 0.0f);
  EXPECT_FLOAT_EQ(n0[2], -1.0f);
  const float s = 1.0f / std::sqrt(3.0f);
  EXPECT_NEAR(n3[0], s, 1e-6);
  EXPECT_NEAR(n3[1], s, 1e-6);
  EXPECT_NEAR(n3[2], s, 1e-6);
}

TEST(MeshIo, StlBinaryRoundTripTetrahedronUpperCaseExtension) {
  const coxa::TriangleMesh original = tetrahedron();
  const fs::path path = tmp_path("tetra.STL");
  coxa::write_stl(original, path);
  const coxa::TriangleMesh read = coxa::read_mesh(path);
  EXPECT_EQ(read.vertex_count(), 4u);
  EXPECT_EQ(canonical_faces(read), canonical_faces(original));
}

TEST(MeshIo, StlBinaryWhoseHeaderStartsWithSolid) {
  // Many exporters put "solid <name>" in the binary header; the size must decide.
  const std::vector<std::array<float, 9>> tris = {{0, 0, 0, 1, 0, 0, 0, 1, 0},
                                                  {1, 0, 0, 1, 1, 0, 0, 1, 0}};
  const fs::path path = write_file("solid_header.stl", binary_stl("solid ascii-looking", tris, 2));
  const coxa::TriangleMesh mesh = coxa::read_mesh(path);
  EXPECT_EQ(mesh.triangle_count(), 2u);
  EXPECT_EQ(mesh.vertex_count(), 4u);
  EXPECT_DOUBLE_EQ(surface_area(mesh), 1.0);
}

TEST(MeshIo, StlAsciiTetrahedronWeldsAndKeepsWinding) {
  const fs::path path = write_file("tetra_ascii.stl", kAsciiTetra);
  const coxa::TriangleMesh mesh = coxa::read_mesh(path);
  EXPECT_EQ(mesh.triangle_count(), 4u);
  EXPECT_EQ(mesh.vertex_count(), 4u);  // includes welding -0 with 0
  EXPECT_EQ(canonical_faces(mesh), canonical_faces(tetrahedron()));
}

TEST(MeshIo, StlAsciiSeveralSolidsAndPolygonFacet) {
  const std::string text =
      "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\n"
      "vertex 0 1 0\nendloop\nendfacet\nendsolid a\n"
      "solid b\nfacet normal 0 0 1\nouter loop\nvertex 5 0 0\nvertex 6 0 0\nvertex 5 1 0\n"
      "endloop\nendfacet\nendsolid b\n";
  const coxa::TriangleMesh mesh = coxa::read_mesh(write_file("two_solids.stl", text));
  EXPECT_EQ(mesh.triangle_count(), 3u);  // the quad is fan-triangulated into 2
  EXPECT_EQ(mesh.vertex_count(), 7u);
  EXPECT_DOUBLE_EQ(surface_area(mesh), 1.5);
}

TEST(MeshIo, StlLargeGridWeldsSharedCorners) {
  // A 300 x 300 cell grid in the plane: 180,000 triangles sharing 301^2 corners.
  constexpr int n = 300;
  coxa::TriangleMesh grid;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) grid.vertices_mm.emplace_back(0.25 * i, 0.5 * j, 0.125 * i);
  }
  const auto id = [](int i, int j) { return static_cast<std::int32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      grid.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      grid.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  const fs::path path = tmp_path("grid.stl");
  coxa::write_stl(grid, path);
  const coxa::TriangleMesh read = coxa::read_mesh(path);
  EXPECT_EQ(read.triangle_count(), grid.triangle_count());
  EXPECT_EQ(read.vertex_count(), grid.vertex_count());
  EXPECT_NEAR(surface_area(read), surface_area(grid), 1e-6 * surface_area(grid));
}

TEST(MeshIo, PlyAsciiSkipsExtraPropertiesAndTriangulatesQuads) {
  // A unit cube with per-vertex normals and colours between the coordinates, quad faces, an
  // extra face property and an extra element, all of which must be skipped.
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n"
      "element vertex 8\r\n"
      "property float nx\r\nproperty float x\r\nproperty uchar red\r\nproperty double y\r\n"
      "property float z\r\nproperty list uchar float extra\r\n"
      "element face 6\r\n"
      "property uchar flags\r\nproperty list uchar int vertex_indices\r\n"
      "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
      "end_header\r\n"
      "0.5 0 255 0 0 0\n"
      "0.5 1 255 0 0 2 7 7\n"
      "0.5 1 255 1 0 1 3.5\n"
      "0.5 0 255 1 0 0\n"
      "0.5 0 255 0 1 0\n"
      "0.5 1 255 0 1 0\n"
      "0.5 1 255 1 1 0\n"
      "0.5 0 255 1 1 0\n"
      "0 4 0 3 2 1\n"
      "0 4 4 5 6 7\n"
      "0 4 0 1 5 4\n"
      "0 4 1 2 6 5\n"
      "0 4 2 3 7 6\n"
      "0 4 3 0 4 7\n"
      "0 1\n";
  const coxa::TriangleMesh mesh = coxa::read_mesh(write_file("cube_ascii.ply", text));
  ASSERT_EQ(mesh.vertex_count(), 8u);
  EXPECT_EQ(mesh.triangle_count(), 12u);
  EXPECT_EQ(mesh.vertices_mm[1], Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(mesh.vertices_mm[6], Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(mesh.triangles[0], (std::array<std::int32_t, 3>{0, 3, 2}));
  EXPECT_EQ(mesh.triangles[1], (std::array<std::int32_t, 3>{0, 2, 1}));
  EXPECT_DOUBLE_EQ(surface_area(mesh), 6.0);
  EXPECT_NO_THROW(coxa::validate_mesh(mesh, "cube"));
}

namespace {

// The octahedron as a binary PLY: double x, float nx, float y, ushort red, double z per
// vertex; faces with an int count and uint indices, after a per-face float.
std::string binary_ply_octahedron(bool big_endian) {
  const coxa::TriangleMesh mesh = octahedron();
  Bytes b(big_endian);
  b.text("ply\nformat ")
      .text(big_endian ? "binary_big_endian" : "binary_little_endian")
      .text(
          " 1.0\nobj_info test\nelement vertex 6\nproperty double x\nproperty float nx\n"
          "property float32 y\nproperty ushort red\nproperty float64 z\n"
          "element face 8\nproperty float quality\nproperty list int uint vertex_indices\n"
          "end_header\n");
  for (const auto& v : mesh.vertices_mm) {
    b.put<double>(v.x()).put<float>(0.25f).put<float>(static_cast<float>(v.y()));
    b.put<std::uint16_t>(65535).put<double>(v.z());
  }
  for (const auto& t : mesh.triangles) {
    b.put<float>(1.0f).put<std::int32_t>(3);
    for (const std::int32_t i : t) b.put<std::uint32_t>(static_cast<std::uint32_t>(i));
  }
  return b.data;
}

}  // namespace

TEST(MeshIo, PlyBinaryLittleEndian) {
  const coxa::TriangleMesh mesh =
      coxa::read_mesh(write_file("octa_le.ply", binary_ply_octahedron(false)));
  EXPECT_EQ(mesh.vertices_mm, octahedron().vertices_mm);
  EXPECT_EQ(mesh.triangles, octahedron().triangles);
}

TEST(MeshIo, PlyBinaryBigEndian) {
  const coxa::TriangleMesh mesh =
      coxa::read_mesh(write_file("octa_be.ply", binary_ply_octahedron(true)));
  EXPECT_EQ(mesh.vertices_mm, octahedron().vertices_mm);
  EXPECT_EQ(mesh.triangles, octahedron().triangles);
}

TEST(MeshIo, ObjQuadsSlashesAndNegativeIndices) {
  const std::string text =
      "# a unit square pyramid\n"
      "mtllib pyramid.mtl\no pyramid\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvn 0 0 -1\n"
      "g base\nusemtl bone\ns off\n"
      "f 1/1/1 4/2/1 3/1/1 2/2/1\n"  // quad, a/b/c
      "v 0.5 0.5 1.0 1.0\n"          // a w component is ignored
      "f 1//1 2//1 -1//1\n"          // a//c with a relative index (-1 = vertex 5)
      "f 2/1 3/2 5/1\n"              // a/b
      "f -2 -1 -3   # comment after a face\n"
      "f -5 -1 -2\n"
      "l 1 2\n";
  const coxa::TriangleMesh mesh = coxa::read_mesh(write_file("pyramid.obj", text));
  ASSERT_EQ(mesh.vertex_count(), 5u);
  ASSERT_EQ(mesh.triangle_count(), 6u);
  using Tri = std::array<std::int32_t, 3>;
  EXPECT_EQ(mesh.triangles[0], (Tri{0, 3, 2}));
  EXPECT_EQ(mesh.triangles[1], (Tri{0, 2, 1}));
  EXPECT_EQ(mesh.triangles[2], (Tri{0, 1, 4}));
  EXPECT_EQ(mesh.triangles[3], (Tri{1, 2, 4}));
  EXPECT_EQ(mesh.triangles[4], (Tri{3, 4, 2}));
  EXPECT_EQ(mesh.triangles[5], (Tri{0, 4, 3}));
  EXPECT_EQ(mesh.vertices_mm[4], Eigen::Vector3d(0.5, 0.5, 1.0));
  EXPECT_NO_THROW(coxa::validate_mesh(mesh, "pyramid"));
}

TEST(MeshIo, RealFemoralHeadCartilageStl) {
  COXA_REAL_DATA_OR_SKIP(path, "visible-human-female-right-hip/VHF_Right_Cartilage_FemurHead_smooth.stl");
  const coxa::TriangleMesh mesh = coxa::read_mesh(path);
  EXPECT_EQ(mesh.triangle_count(), 22948u);
  EXPECT_EQ(mesh.vertex_count(), 11476u);
  EXPECT_NO_THROW(coxa::validate_mesh(mesh, "femoral head cartilage"));
  // A femoral head cartilage layer spans a few centimetres; a mm/m mix-up would show here.
  Eigen::Vector3d lo = mesh.vertices_mm[0], hi = mesh.vertices_mm[0];
  for (const auto& v : mesh.vertices_mm) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double extent = (hi - lo).maxCoeff();
  EXPECT_GT(extent, 20.0);
  EXPECT_LT(extent, 100.0);
}

// ---- read errors -------------------------------------------------------------------------

TEST(MeshIo, ErrorMissingFile) {
  expect_read_error(tmp_path("does_not_exist.stl"), {"does not exist"});
}

TEST(MeshIo, ErrorDirectory) {
  const fs::path dir = tmp_path("a_directory.stl");
  fs::create_directories(dir);
  expect_read_error(dir, {"directory"});
}

TEST(MeshIo, ErrorDanglingSymlink) {
  // An unopenable path that root cannot read either (permission bits do not stop root).
  const fs::path link = tmp_path("dangling.stl");
  fs::remove(link);
  fs::create_symlink(tmp_path("does_not_exist_target.stl"), link);
  EXPECT_THROW(coxa::read_mesh(link), coxa::InputError);
}

TEST(MeshIo, ErrorUnknownExtension) {
  const fs::path path = write_file("mesh.vtk", "whatever");
  expect_read_error(path, {"unknown", ".vtk", ".stl"});
  expect_read_error(write_file("no_extension", "x"), {"unknown"});
}

TEST(MeshIo, ErrorEmptyFile) {
  expect_read_error(write_file("empty.stl", ""), {"empty"});
  expect_read_error(write_file("empty.ply", ""), {"empty"});
  expect_read_error(write_file("empty.obj", ""), {"empty"});
}

TEST(MeshIo, ErrorZeroTriangles) {
  expect_read_error(write_file("zero_binary.stl", binary_stl("binary", {}, 0)), {"0 triangles"});
  expect_read_error(write_file("zero_ascii.stl", "solid x\nendsolid x\n"), {"0 triangles"});
  expect_read_error(write_file("only_vertices.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
                    {"0 triangles"});
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n";
  expect_read_error(write_file("no_faces.ply", ply), {"0 triangles"});
}

TEST(MeshIo, ErrorTruncatedBinaryStl) {
  std::vector<std::array<float, 9>> tris(59, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  // Declares 1000 triangles but holds 59: 84 + 59 * 50 = 3034 bytes.
  const fs::path path = write_file("truncated.stl", binary_stl("binary", tris, 1000));
  expect_read_error(path, {"promises 1000 triangles", "50084 bytes", "3034 bytes", "truncated"});
  // Even when the header begins with "solid", binary records are not mistaken for text.
  const fs::path solid = write_file("truncated_solid.stl", binary_stl("solid x", tris, 1000));
  expect_read_error(solid, {"promises 1000", "truncated"});
  expect_read_error(write_file("tiny.stl", std::string(40, '\x01')), {"40 bytes", "84"});
}

TEST(MeshIo, ErrorTruncatedOrGarbledAsciiStl) {
  const std::string full = kAsciiTetra;
  const std::string cut = full.substr(0, full.find("vertex 1.0e1"));
  expect_read_error(write_file("cut_ascii.stl", cut), {"ASCII STL", "truncated"});
  std::string garbled = full;
  garbled.replace(garbled.find("1.0e1"), 5, "1.0eX");
  expect_read_error(write_file("garbled_ascii.stl", garbled), {"'1.0eX'", "line 12", "number"});
  std::string missing = full;
  missing.replace(missing.find("outer loop"), 10, "outer");
  expect_read_error(write_file("missing_loop.stl", missing), {"line 4", "'loop'"});
  std::string two_vertices = full;
  two_vertices.erase(two_vertices.find("      vertex 0 10 0\n"), 20);
  expect_read_error(write_file("two_vertices.stl", two_vertices), {"2 vertices", "at least 3"});
}

TEST(MeshIo, ErrorNonFiniteCoordinates) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  expect_read_error(write_file("nan.stl", binary_stl("b", {{0, 0, 0, 1, nan, 0, 0, 1, 0}}, 1)),
                    {"triangle 0 vertex 1", "nan", "finite"});
  expect_read_error(write_file("inf.stl", binary_stl("b", {{0, 0, 0, 1, 0, 0, 0, inf, 0}}, 1)),
                    {"inf", "finite"});
  std::string ascii = kAsciiTetra;
  ascii.replace(ascii.find("vertex 0 0 10"), 13, "vertex 0 0 inf");
  expect_read_error(write_file("inf_ascii.stl", ascii), {"inf", "finite"});
  expect_read_error(write_file("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"),
                    {"line 2", "nan", "finite"});
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 -inf\n0 1 0\n3 0 1 2\n";
  expect_read_error(write_file("inf.ply", ply), {"vertex 1", "inf", "finite"});
}

TEST(MeshIo, ErrorPlyHeader) {
  const std::string tail =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  // The good file first, so that each failure below is the one edit's doing.
  EXPECT_EQ(
      coxa::read_mesh(write_file("good.ply", "ply\nformat ascii 1.0\n" + tail)).triangle_count(),
      1u);
  expect_read_error(write_file("magic.ply", "plx\nformat ascii 1.0\n" + tail), {"'ply'"});
  expect_read_error(write_file("format.ply", "ply\nformat utf8 1.0\n" + tail),
                    {"line 2", "utf8", "ascii"});
  expect_read_error(write_file("noformat.ply", "ply\n" + tail), {"format"});
  std::string bad_type = "ply\nformat ascii 1.0\n" + tail;
  bad_type.replace(bad_type.find("float y"), 5, "real");
  expect_read_error(write_file("type.ply", bad_type), {"line 5", "unknown property type", "real"});
  std::string no_z = "ply\nformat ascii 1.0\n" + tail;
  no_z.replace(no_z.find("property float z"), 16, "property float w");
  expect_read_error(write_file("noz.ply", no_z), {"'z'"});
  std::string no_list = "ply\nformat ascii 1.0\n" + tail;
  no_list.replace(no_list.find("vertex_indices"), 14, "something_else");
  expect_read_error(write_file("nolist.ply", no_list), {"vertex_indices"});
  const std::string no_end = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n";
  expect_read_error(write_file("noend.ply", no_end), {"end_header"});
  std::string bad_count = "ply\nformat ascii 1.0\n" + tail;
  bad_count.replace(bad_count.find("vertex 3"), 8, "vertex -3");
  expect_read_error(write_file("count.ply", bad_count), {"line 3", "count"});
}

TEST(MeshIo, ErrorPlyTruncatedBody) {
  const std::string binary = binary_ply_octahedron(false);
  expect_read_error(write_file("cut_le.ply", binary.substr(0, binary.size() - 7)),
                    {"element 'face' 7 of 8", "truncated"});
  const std::string big = binary_ply_octahedron(true);
  const std::size_t body = big.find("end_header\n") + 11;
  expect_read_error(write_file("cut_be.ply", big.substr(0, body + 30)),
                    {"element 'vertex' 1 of 6", "truncated"});
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  expect_read_error(write_file("cut_ascii.ply", ascii), {"element 'face' 1 of 2", "truncated"});
  std::string garbled = ascii;
  garbled.replace(garbled.find("1 0 0"), 5, "1 zero 0");
  expect_read_error(write_file("garbled.ply", garbled), {"'zero'", "number"});
}

TEST(MeshIo, ErrorPlyIndexOutOfRange) {
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  expect_read_error(write_file("range.ply", ply), {"vertex index 3", "[0, 3)"});
  std::string negative = ply;
  negative.replace(negative.rfind("3 0 1 3"), 7, "3 0 -1 2");
  expect_read_error(write_file("negative.ply", negative), {"vertex index -1"});
  std::string two = ply;
  two.replace(two.rfind("3 0 1 3"), 7, "2 0 1");
  expect_read_error(write_file("two.ply", two), {"2 vertex indices", "at least 3"});
}

TEST(MeshIo, ErrorObjIndexOutOfRange) {
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_read_error(write_file("high.obj", vertices + "f 1 2 4\n"),
                    {"line 4", "4", "out of range", "3 vertices"});
  expect_read_error(write_file("rel.obj", vertices + "f -1 -2 -4\n"),
                    {"line 4", "'-4'", "out of range"});
  expect_read_error(write_file("zero.obj", vertices + "f 0 1 2\n"), {"line 4", "'0'"});
  expect_read_error(write_file("word.obj", vertices + "f 1 2 x/1\n"), {"'x/1'"});
  expect_read_error(write_file("short.obj", vertices + "f 1 2\n"), {"2 vertices"});
  expect_read_error(write_file("badv.obj", "v 0 0\n"), {"line 1", "3 numbers"});
}

// ---- validate_mesh -----------------------------------------------------------------------

TEST(MeshIo, ValidateRejectsEmptyMesh) {
  coxa::TriangleMesh mesh;
  mesh.vertices_mm = {{0, 0, 0}};
  expect_input_error([&] { coxa::validate_mesh(mesh, "femur mesh 'f.stl'"); },
                     {"femur mesh 'f.stl'", "0 triangles"});
}

TEST(MeshIo, ValidateRejectsNonFiniteCoordinates) {
  coxa::TriangleMesh mesh = octahedron();
  mesh.vertices_mm[3].y() = std::numeric_limits<double>::quiet_NaN();
  mesh.vertices_mm[5].x() = std::numeric_limits<double>::infinity();
  expect_input_error([&] { coxa::validate_mesh(mesh, "acetabulum"); },
                     {"acetabulum", "2 vertices", "non-finite", "vertex 3"});
}

TEST(MeshIo, ValidateRejectsIndexOutOfRange) {
  coxa::TriangleMesh mesh = octahedron();
  mesh.triangles[2][1] = 6;
  mesh.triangles[6][0] = -1;
  expect_input_error([&] { coxa::validate_mesh(mesh, "acetabulum"); },
                     {"acetabulum", "2 triangles", "out of range", "triangle 2", "[0, 6)"});
}

TEST(MeshIo, ValidateRejectsDegenerateTriangles) {
  coxa::TriangleMesh mesh = octahedron();
  // Triangle 8: three collinear points; triangle 9: a repeated index; triangle 10: area
  // 5e-13 mm^2, below the 1e-12 mm^2 threshold.
  mesh.vertices_mm.push_back({2, 0, 0});
  mesh.vertices_mm.push_back({3, 0, 0});
  mesh.vertices_mm.push_back({0.5, 5e-13, 0});  // over a base of length 2: area 5e-13
  mesh.triangles.push_back({0, 6, 7});
  mesh.triangles.push_back({1, 1, 2});
  mesh.triangles.push_back({0, 8, 1});
  expect_input_error([&] { coxa::validate_mesh(mesh, "femoral head"); },
                     {"femoral head", "3 degenerate", "triangle 8", "area 0 mm^2"});

  coxa::TriangleMesh repeated = octahedron();
  repeated.triangles[4] = {2, 5, 2};
  expect_input_error([&] { coxa::validate_mesh(repeated, "femoral head"); },
                     {"1 degenerate", "triangle 4", "repeats a vertex index"});

  coxa::TriangleMesh small = octahedron();
  for (auto& v : small.vertices_mm) v *= 1e-3;  // 1 um octahedron: areas ~9e-7 mm^2, valid
  EXPECT_NO_THROW(coxa::validate_mesh(small, "tiny"));
}

TEST(MeshIo, WriteStlToMissingDirectoryThrowsIoError) {
  const fs::path path = tmp_path("no_such_dir") / "x.stl";
  EXPECT_THROW(coxa::write_stl(tetrahedron(), path), coxa::IoError);
  coxa::TriangleMesh bad = tetrahedron();
  bad.triangles[1][2] = 4;
  EXPECT_THROW(coxa::write_stl(bad, tmp_path("bad_index.stl")), coxa::InputError);
}
