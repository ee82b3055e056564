// Helpers shared by the unit tests: scratch folders, analytic models built through the real
// mesh path, running the coxa executable.
#pragma once
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "coxa/config.hpp"
#include "coxa/contact_solver.hpp"
#include "coxa/geometry.hpp"
#include "coxa/mesh.hpp"
#include "coxa/prepare.hpp"

namespace coxa::test {

// A fresh folder under the build tree for one test.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir = std::filesystem::path(COXA_TEST_TMP_DIR) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The folder of the optional real data (docs/real-data.md): $COXA_DATA_DIR when set, else
// ../shared/data beside the repository when it exists; empty when neither is there.
inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("COXA_DATA_DIR"); env && *env) return env;
  const auto beside = std::filesystem::path(COXA_SOURCE_DIR) / ".." / "shared" / "data";
  return std::filesystem::exists(beside) ? beside : std::filesystem::path{};
}

// The real-data file or folder `relative` under data_dir(); skips the test (saying which path
// is missing and how to provide it) when it is absent.
#define COXA_REAL_DATA_OR_SKIP(var, relative)                                                  \
  const std::filesystem::path var = ::coxa::test::data_dir() / (relative);                     \
  if (::coxa::test::data_dir().empty() || !std::filesystem::exists(var))                       \
    GTEST_SKIP() << "real data " << (relative)                                                 \
                 << " not found: set COXA_DATA_DIR to the folder that holds it (docs/real-data.md)"

// Runs the coxa executable with `args` (a shell-quoted string); returns its exit code.
inline int run_coxa(const std::string& args, const std::string& log_file = "/dev/null") {
  const std::string cmd = std::string("\"") + COXA_BINARY + "\" " + args + " >" + log_file + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// An acetabular cap of radius socket_radius_mm about +z (superior) in the hip frame of a right
// hip, around a head sphere of radius head_radius_mm, both centred at the origin; built by
// writing the cap as an STL and reading it back through prepare_from_meshes, the path
// `coxa prepare` takes.
inline JointModel cap_model_through_mesh_path(double socket_radius_mm, double head_radius_mm,
                                              double half_angle_deg, int rings,
                                              const std::string& name) {
  // Superior is +z in both LPS and the hip frame.
  MeshPrepareInput in;
  in.acetabulum = make_spherical_cap(Eigen::Vector3d::Zero(), socket_radius_mm,
                                     Eigen::Vector3d::UnitZ(), half_angle_deg, rings);
  // Unique per process and call: ctest runs tests in parallel processes.
  static int calls = 0;
  const auto stl = scratch_dir("cap-" + name + "-" + std::to_string(static_cast<long>(::getpid())) +
                               "-" + std::to_string(++calls)) / "cap.stl";
  write_stl(in.acetabulum, stl);
  in.acetabulum = read_mesh(stl);
  in.head_sphere = HeadSphere{Eigen::Vector3d::Zero(), head_radius_mm};
  in.side = Side::right;
  JointSurfaceConfig js;
  js.max_gap_mm = 10.0;
  js.max_normal_angle_deg = 60.0;
  return prepare_from_meshes(in, js);
}

// Mechanics parameters with a load of `force_n` newtons applied to the pelvis along `dir`
// through the head centre.
inline MechanicsParams params_with_load(const JointModel& model, double force_n,
                                        const Eigen::Vector3d& dir, SpringModel springs,
                                        PelvisDofs dofs) {
  MechanicsParams p;
  p.springs = springs;
  p.dofs = dofs;
  p.force_n = force_n * dir.normalized();
  p.force_point_mm = model.head_center_mm;
  return p;
}

// Normal relative displacement at each centroid for a solved result (mm, > 0 compression).
inline std::vector<double> normal_gaps(const JointModel& model, const ContactResult& r) {
  std::vector<double> d(model.surface.size());
  const Eigen::Vector3d u = r.displacement.head<3>(), th = r.displacement.tail<3>();
  for (std::size_t e = 0; e < d.size(); ++e)
    d[e] = model.surface.normal[e].dot(
        u + th.cross(model.surface.centroid(e) - model.pelvis_reference_mm));
  return d;
}

// `model` stretched by `factor` along x (the hip frame's lateral axis): an ellipsoidal socket
// whose normals no longer meet in one point, so a load off its axis makes later active-set
// passes bring back springs the first one released. Areas and normals follow the new shape.
inline JointModel stretched_along_x(JointModel model, double factor) {
  for (auto& v : model.surface.vertices_mm) v.x() *= factor;
  for (std::size_t e = 0; e < model.surface.size(); ++e) {
    const Eigen::Vector3d a = model.surface.vertex(e, 0), b = model.surface.vertex(e, 1),
                          c = model.surface.vertex(e, 2);
    Eigen::Vector3d n = (b - a).cross(c - a);
    model.surface.area_mm2[e] = 0.5 * n.norm();
    n.normalize();
    if (n.dot(-(a + b + c) / 3.0) < 0) n = -n;
    model.surface.normal[e] = n;
  }
  model.validate();
  return model;
}

}  // namespace coxa::test
