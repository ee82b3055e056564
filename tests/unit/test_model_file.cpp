// model.h5 and result files: a hand-built JointModel survives write_model + read_model
// exactly, provenance is stamped, malformed files are refused naming file, dataset and
// shapes, and /analysis holds what write_analysis was given.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "coxa/error.hpp"
#include "io/model_file.hpp"

namespace {

namespace fs = std::filesystem;
using coxa::JointModel;
using coxa::h5::File;
using coxa::h5::hsize;

fs::path scratch() {
  const fs::path dir = fs::path(COXA_TEST_TMP_DIR) / "model_file";
  fs::create_directories(dir);
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path p = dir / (std::string(info->name()) + ".h5");
  fs::remove(p);
  return p;
}

// Three triangles of a small non-planar patch above the head; normals and areas follow
// from the vertices so validate() accepts the model.
JointModel small_model() {
  JointModel m;
  auto& s = m.surface;
  s.vertices_mm = {{0, 0, 20}, {10, 0, 20.5}, {0, 10, 21}, {10, 10, 22}, {-5, 5, 19.25}};
  s.triangles = {{0, 1, 2}, {1, 3, 2}, {4, 0, 2}};
  for (std::size_t t = 0; t < s.size(); ++t) {
    const Eigen::Vector3d c =
        (s.vertex(t, 1) - s.vertex(t, 0)).cross(s.vertex(t, 2) - s.vertex(t, 0));
    s.area_mm2.push_back(0.5 * c.norm());
    s.normal.push_back(-c.normalized());  // toward the head centre below
    s.thickness_mm.push_back(2.0 + 0.5 * static_cast<double>(t));
  }
  m.head_center_mm = {0.0, 0.0, 0.0};
  m.head_radius_mm = 24.75;
  m.pelvis_reference_mm = {1.5, -2.0, 30.0};
  m.side = coxa::Side::left;
  // A mirrored (left) hip: x flipped, then a translation into patient mm.
  m.hip_to_patient << -1, 0, 0, 101.5,  //
      0, 0.8, -0.6, -20.25,             //
      0, 0.6, 0.8, 310.0,               //
      0, 0, 0, 1;
  m.frame_source = "patient_axes";
  m.source_description = "meshes: acetabulum.stl + sphere";
  return m;
}

void write_model_file(const fs::path& p, const JointModel& model) {
  File f = File::create(p);
  coxa::write_provenance(
      f, {"schema = 1\n[material]\nyoungs_modulus_mpa = 15.0\n", "cpu", "cpu", "prepare"});
  coxa::write_model(f, model);
}

template <typename F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const coxa::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return "";
}

void expect_contains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

TEST(ModelFile, WriteReadRoundTripIsExact) {
  const fs::path p = scratch();
  const JointModel in = small_model();
  in.validate();
  write_model_file(p, in);

  const JointModel out = coxa::read_model(File::open_read(p));
  const auto& a = in.surface;
  const auto& b = out.surface;
  EXPECT_EQ(b.vertices_mm, a.vertices_mm);
  EXPECT_EQ(b.triangles, a.triangles);
  EXPECT_EQ(b.normal, a.normal);
  EXPECT_EQ(b.area_mm2, a.area_mm2);
  EXPECT_EQ(b.thickness_mm, a.thickness_mm);
  EXPECT_EQ(out.head_center_mm, in.head_center_mm);
  EXPECT_EQ(out.head_radius_mm, 24.75);
  EXPECT_EQ(out.pelvis_reference_mm, in.pelvis_reference_mm);
  EXPECT_EQ(out.side, coxa::Side::left);
  EXPECT_EQ(out.hip_to_patient, in.hip_to_patient);
  EXPECT_EQ(out.frame_source, "patient_axes");
  EXPECT_EQ(out.source_description, "meshes: acetabulum.stl + sphere");
}

TEST(ModelFile, LayoutShapesAndUnitsFollowTheInterface) {
  const fs::path p = scratch();
  write_model_file(p, small_model());
  File f = File::open_read(p);
  const std::string g = "/model/joint_surface/";
  EXPECT_EQ(f.read_f64(g + "vertices").dims, (std::vector<hsize>{5, 3}));
  EXPECT_EQ(f.read_i32(g + "triangles").dims, (std::vector<hsize>{3, 3}));
  EXPECT_EQ(f.read_i32(g + "triangles").data[3], 1);  // row-major: row 1 = {1, 3, 2}
  EXPECT_EQ(f.read_f64(g + "area_mm2").dims, (std::vector<hsize>{3}));
  EXPECT_EQ(f.attr_string(g + "vertices", "units"), "mm");
  EXPECT_EQ(f.attr_string(g + "triangles", "units"), "");
  EXPECT_EQ(f.attr_string(g + "normals", "units"), "1");
  EXPECT_EQ(f.attr_string(g + "area_mm2", "units"), "mm^2");
  EXPECT_EQ(f.attr_string(g + "thickness_mm", "units"), "mm");
  EXPECT_EQ(f.attr_string("/model/head_radius_mm", "units"), "mm");
  EXPECT_TRUE(f.read_f64("/model/head_radius_mm").dims.empty());
  EXPECT_EQ(f.read_string("/model/side"), "left");
  const auto frame = f.read_f64("/model/hip_frame");
  EXPECT_EQ(frame.dims, (std::vector<hsize>{4, 4}));
  EXPECT_EQ(frame.data[3], 101.5);  // (0,3): the translation's x, row-major
  EXPECT_EQ(frame.data[6], -0.6);   // (1,2)
  EXPECT_EQ(frame.data[15], 1.0);
  EXPECT_EQ(f.attr_string("/model/hip_frame", "units"), "mm");
}

TEST(ModelFile, ProvenanceIsStampedOnTheRoot) {
  const fs::path p = scratch();
  write_model_file(p, small_model());
  File f = File::open_read(p);
  EXPECT_EQ(f.attr_string("/", "coxa_version"), COXA_VERSION);
  EXPECT_EQ(f.attr_double("/", "schema_version"), 1.0);
  const std::string created = f.attr_string("/", "created_utc").value_or("");
  EXPECT_TRUE(std::regex_match(created, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
      << created;
  EXPECT_EQ(f.attr_string("/", "config_toml"),
            "schema = 1\n[material]\nyoungs_modulus_mpa = 15.0\n");
  EXPECT_EQ(f.attr_string("/", "backend"), "cpu");
  EXPECT_EQ(f.attr_string("/", "device"), "cpu");
  EXPECT_EQ(f.attr_string("/", "command"), "prepare");
}

TEST(ModelFile, WronglyShapedDatasetNamesFileDatasetAndShapes) {
  const fs::path p = scratch();
  write_model_file(p, small_model());
  {
    File f = File::open_write(p);
    f.write("/model/joint_surface/triangles", std::vector<std::int32_t>{0, 1, 2, 3, 4, 0}, {3, 2},
            "");
  }
  const std::string msg = input_error([&] { coxa::read_model(File::open_read(p)); });
  expect_contains(msg, "model file '" + p.string() + "'");
  expect_contains(msg, "'/model/joint_surface/triangles'");
  expect_contains(msg, "shape (3,2)");
  expect_contains(msg, "expected (m,3)");

  write_model_file(p, small_model());
  {
    File f = File::open_write(p);
    f.write("/model/joint_surface/area_mm2", std::vector<double>{1, 2}, {2}, "mm^2");
  }
  const std::string msg2 = input_error([&] { coxa::read_model(File::open_read(p)); });
  expect_contains(msg2, "'/model/joint_surface/area_mm2' has shape (2); expected (3)");

  write_model_file(p, small_model());
  {
    File f = File::open_write(p);
    f.write("/model/hip_frame", std::vector<double>(12, 0.0), {3, 4}, "mm");
  }
  const std::string msg3 = input_error([&] { coxa::read_model(File::open_read(p)); });
  expect_contains(msg3, "'/model/hip_frame' has shape (3,4); expected (4,4)");
}

TEST(ModelFile, MissingDatasetIsNamed) {
  const fs::path p = scratch();
  write_model_file(p, small_model());
  hid_t id = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(id, 0);
  ASSERT_GE(H5Ldelete(id, "/model/head_radius_mm", H5P_DEFAULT), 0);
  H5Fclose(id);
  const std::string msg = input_error([&] { coxa::read_model(File::open_read(p)); });
  expect_contains(msg,
                  "model file '" + p.string() + "': dataset '/model/head_radius_mm' is missing");
}

TEST(ModelFile, InconsistentContentIsAnInputErrorNamingTheFile) {
  const fs::path p = scratch();
  JointModel bad = small_model();
  bad.surface.thickness_mm[1] = -1.0;
  write_model_file(p, bad);
  const std::string msg = input_error([&] { coxa::read_model(File::open_read(p)); });
  expect_contains(msg, "model file '" + p.string() + "'");
  expect_contains(msg, "thickness");

  write_model_file(p, small_model());
  {
    File f = File::open_write(p);
    f.write_string("/model/side", "middle");
  }
  const std::string msg2 = input_error([&] { coxa::read_model(File::open_read(p)); });
  expect_contains(msg2, "'/model/side' is \"middle\"");
}

TEST(ModelFile, AnalysisRoundTripOfKeyFields) {
  const fs::path p = scratch();
  coxa::ContactResult r;
  r.status = coxa::SolveStatus::not_converged;
  r.iterations = 7;
  r.message = "active set still changing";
  r.pressure_mpa = {1.5, 0.0, 2.25};
  r.shear_x_mpa = {0.1, 0.0, -0.2};
  r.shear_y_mpa = {0.0, 0.0, 0.3};
  r.active = {1, 0, 1};
  r.displacement << 0.01, -0.02, 0.03, 1e-4, -2e-4, 3e-4;
  r.peak_pressure_mpa = 2.25;
  r.mean_pressure_mpa = 1.8;
  r.contact_area_mm2 = 62.5;
  r.contact_force_n = {10, -20, 1500};
  r.equilibrium_residual = 1e-12;
  coxa::ResolvedLoad load;
  load.preset = "seed";
  load.magnitude_n = 1500;
  load.direction = {0.0, 0.6, -0.8};
  load.force_n = {0.0, 900.0, -1200.0};
  load.point_mm = {0.0, 0.0, 0.0};
  load.point_description = "head_center";
  {
    File f = File::create(p);
    coxa::write_analysis(f, r, load, 15.0, -5.0);
  }
  File f = File::open_read(p);
  const std::string g = "/analysis/";
  EXPECT_EQ(f.read_f64(g + "pressure_mpa").data, r.pressure_mpa);
  EXPECT_EQ(f.attr_string(g + "pressure_mpa", "units"), "MPa");
  EXPECT_EQ(f.read_f64(g + "shear_y_mpa").data, r.shear_y_mpa);
  EXPECT_EQ(f.read_u8(g + "active").data, r.active);
  const auto u = f.read_f64(g + "displacement");
  EXPECT_EQ(u.dims, (std::vector<hsize>{6}));
  EXPECT_EQ(u.data, (std::vector<double>{0.01, -0.02, 0.03, 1e-4, -2e-4, 3e-4}));
  EXPECT_EQ(f.attr_string(g + "displacement", "units"), "mm,mm,mm,rad,rad,rad");
  EXPECT_EQ(f.read_scalar_f64(g + "peak_pressure_mpa"), 2.25);
  EXPECT_EQ(f.read_scalar_f64(g + "contact_area_mm2"), 62.5);
  EXPECT_EQ(f.attr_string(g + "contact_area_mm2", "units"), "mm^2");
  EXPECT_EQ(f.read_i32(g + "iterations").data, (std::vector<std::int32_t>{7}));
  EXPECT_EQ(f.read_i32(g + "status").data, (std::vector<std::int32_t>{4}));
  EXPECT_EQ(f.attr_string(g + "status", "names"), coxa::solve_status_names());
  EXPECT_EQ(f.attr_string(g + "status", "message"), "active set still changing");
  EXPECT_EQ(f.read_f64(g + "load_n").data, (std::vector<double>{0.0, 900.0, -1200.0}));
  EXPECT_EQ(f.attr_string(g + "load_n", "units"), "N");
  EXPECT_EQ(f.attr_string("/analysis", "preset"), "seed");
  EXPECT_EQ(f.attr_string("/analysis", "load_point"), "head_center");
  EXPECT_EQ(f.read_scalar_f64(g + "anterior_deg"), 15.0);
  EXPECT_EQ(f.read_scalar_f64(g + "lateral_deg"), -5.0);
  EXPECT_EQ(f.attr_string(g + "lateral_deg", "units"), "deg");
}

}  // namespace
