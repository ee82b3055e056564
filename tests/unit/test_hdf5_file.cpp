// The HDF5 wrappers: every dataset and attribute type round-trips (values, shape, units),
// h5py-style variable-length strings and bool enums are read, errors name file and object,
// chunked float32 slabs, and AtomicPath leaves a complete file or none.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"

namespace {

namespace fs = std::filesystem;
using coxa::h5::File;
using coxa::h5::hsize;

// One file per test, named after it: ctest runs the tests as parallel processes.
fs::path scratch(const std::string& suffix = ".h5") {
  const fs::path dir = fs::path(COXA_TEST_TMP_DIR) / "hdf5_file";
  fs::create_directories(dir);
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path p = dir / (std::string(info->name()) + suffix);
  fs::remove(p);
  return p;
}

template <typename F>
std::string error_text(F&& f) {
  try {
    f();
  } catch (const coxa::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return "";
}

TEST(Hdf5File, Float64RoundTripWithShapeAndUnits) {
  const fs::path p = scratch();
  const std::vector<double> values{1.5, -2.25, 3e-12, 4e9, 0.0, -0.0};
  {
    File f = File::create(p);
    f.write("/a/b/vertices", values, {2, 3}, "mm");  // intermediate groups created
  }
  File f = File::open_read(p);
  EXPECT_TRUE(f.exists("/a"));
  EXPECT_TRUE(f.exists("/a/b"));
  EXPECT_TRUE(f.exists("/a/b/vertices"));
  EXPECT_FALSE(f.exists("/a/c/vertices"));
  const auto a = f.read_f64("/a/b/vertices");
  EXPECT_EQ(a.dims, (std::vector<hsize>{2, 3}));
  EXPECT_EQ(a.data, values);
  EXPECT_EQ(f.attr_string("/a/b/vertices", "units"), "mm");
}

TEST(Hdf5File, Float32RoundTripReadAsDouble) {
  const fs::path p = scratch();
  const std::vector<float> values{0.5f, 1.25f, -3.0f, 1e-3f};
  {
    File f = File::create(p);
    f.write("/x", values, {4}, "MPa");
  }
  File f = File::open_read(p);
  const auto a = f.read_f64("/x");
  ASSERT_EQ(a.dims, (std::vector<hsize>{4}));
  for (std::size_t i = 0; i < values.size(); ++i)
    EXPECT_EQ(a.data[i], static_cast<double>(values[i]));
  EXPECT_EQ(f.attr_string("/x", "units"), "MPa");
}

TEST(Hdf5File, Int32AndUint8RoundTrip) {
  const fs::path p = scratch();
  const std::vector<std::int32_t> tri{0, 1, 2, 2, 1, 2147483647, -2147483647 - 1, 7, 8};
  const std::vector<std::uint8_t> active{0, 1, 255, 1};
  {
    File f = File::create(p);
    f.write("/m/triangles", tri, {3, 3}, "");
    f.write("/m/active", active, {4}, "1");
  }
  File f = File::open_read(p);
  const auto t = f.read_i32("/m/triangles");
  EXPECT_EQ(t.dims, (std::vector<hsize>{3, 3}));
  EXPECT_EQ(t.data, tri);
  EXPECT_EQ(f.attr_string("/m/triangles", "units"), "");
  const auto a = f.read_u8("/m/active");
  EXPECT_EQ(a.dims, (std::vector<hsize>{4}));
  EXPECT_EQ(a.data, active);
  EXPECT_EQ(f.attr_string("/m/active", "units"), "1");
  // Any integer type reads as int32 when the values fit.
  EXPECT_EQ(f.read_i32("/m/active").data, (std::vector<std::int32_t>{0, 1, 255, 1}));
}

TEST(Hdf5File, ScalarsHaveNoDimensions) {
  const fs::path p = scratch();
  {
    File f = File::create(p);
    f.write_scalar("/r/head_radius_mm", 24.5, "mm");
    f.write_scalar("/r/iterations", std::int32_t{17}, "1");
  }
  File f = File::open_read(p);
  EXPECT_EQ(f.read_scalar_f64("/r/head_radius_mm"), 24.5);
  EXPECT_TRUE(f.read_f64("/r/head_radius_mm").dims.empty());
  EXPECT_EQ(f.attr_string("/r/head_radius_mm", "units"), "mm");
  const auto it = f.read_i32("/r/iterations");
  EXPECT_TRUE(it.dims.empty());
  EXPECT_EQ(it.data, (std::vector<std::int32_t>{17}));
  EXPECT_EQ(f.read_scalar_f64("/r/iterations"), 17.0);  // integers convert
  EXPECT_EQ(f.attr_string("/r/iterations", "units"), "1");
}

TEST(Hdf5File, StringDatasetsRoundTripIncludingEmptyAndUtf8) {
  const fs::path p = scratch();
  const std::string utf8 =
      "H\xc3\xbc"
      "fte \xe2\x80\x93 right";  // "Hüfte – right"
  {
    File f = File::create(p);
    f.write_string("/model/side", "left");
    f.write_string("/model/empty", "");
    f.write_string("/model/utf8", utf8);
  }
  File f = File::open_read(p);
  EXPECT_EQ(f.read_string("/model/side"), "left");
  EXPECT_EQ(f.read_string("/model/empty"), "");
  EXPECT_EQ(f.read_string("/model/utf8"), utf8);
}

TEST(Hdf5File, AttributesOfEveryTypeRoundTrip) {
  const fs::path p = scratch();
  const std::string long_text(100000, 'x');  // beyond the 64 KiB compact-attribute limit
  {
    File f = File::create(p);
    f.create_group("/sweep/optimum");
    f.create_group("/sweep/optimum");  // again: fine
    f.set_attr("/", "backend", "cpu");
    f.set_attr("/", "config_toml", long_text);
    f.set_attr("/sweep/optimum", "anterior_deg", 12.5);
    f.set_attr("/sweep/optimum", "count", std::int64_t{-42});
    f.set_attr("/sweep/optimum", "lateral_deg", 1.0);
    f.set_attr("/sweep/optimum", "lateral_deg", 30.0);  // replaced, not duplicated
    f.set_attr("/", "empty", "");
  }
  File f = File::open_read(p);
  EXPECT_EQ(f.attr_string("/", "backend"), "cpu");
  EXPECT_EQ(f.attr_string("/", "config_toml"), long_text);
  EXPECT_EQ(f.attr_string("/", "empty"), "");
  EXPECT_EQ(f.attr_double("/sweep/optimum", "anterior_deg"), 12.5);
  EXPECT_EQ(f.attr_double("/sweep/optimum", "lateral_deg"), 30.0);
  EXPECT_EQ(f.attr_double("/sweep/optimum", "count"), -42.0);
  EXPECT_FALSE(f.attr_string("/", "absent").has_value());
  EXPECT_FALSE(f.attr_double("/no/such/group", "anterior_deg").has_value());
  // A string is not a number and vice versa: an error, not a silent nullopt.
  EXPECT_THROW(f.attr_double("/", "backend"), coxa::InputError);
  EXPECT_THROW(f.attr_string("/sweep/optimum", "anterior_deg"), coxa::InputError);
}

TEST(Hdf5File, RewritingADatasetReplacesIt) {
  const fs::path p = scratch();
  {
    File f = File::create(p);
    f.write("/a", std::vector<double>{1, 2, 3}, {3}, "mm");
  }
  {
    File f = File::open_write(p);
    f.write("/a", std::vector<double>{9, 8}, {2}, "N");
    f.write_scalar("/b", 5.0, "1");
  }
  File f = File::open_read(p);
  EXPECT_EQ(f.read_f64("/a").data, (std::vector<double>{9, 8}));
  EXPECT_EQ(f.attr_string("/a", "units"), "N");
  EXPECT_EQ(f.read_scalar_f64("/b"), 5.0);
}

// What h5py writes by default: variable-length strings, numpy bool as an int8 enum, int64.
void write_like_h5py(const fs::path& p) {
  hid_t file = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t scalar = H5Screate(H5S_SCALAR);
  hid_t vstr = H5Tcopy(H5T_C_S1);
  H5Tset_size(vstr, H5T_VARIABLE);
  H5Tset_cset(vstr, H5T_CSET_UTF8);
  const char* side = "right";
  hid_t ds = H5Dcreate2(file, "side", vstr, scalar, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, vstr, H5S_ALL, H5S_ALL, H5P_DEFAULT, &side);
  const char* source = "meshes: a.stl + sphere";
  hid_t at = H5Acreate2(ds, "source", vstr, scalar, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(at, vstr, &source);
  H5Aclose(at);
  H5Dclose(ds);

  hid_t boolean = H5Tenum_create(H5T_NATIVE_INT8);
  std::int8_t no = 0, yes = 1;
  H5Tenum_insert(boolean, "FALSE", &no);
  H5Tenum_insert(boolean, "TRUE", &yes);
  const hsize_t n = 4;
  hid_t space = H5Screate_simple(1, &n, nullptr);
  const std::int8_t flags[4] = {1, 0, 0, 1};
  ds = H5Dcreate2(file, "active", boolean, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, boolean, H5S_ALL, H5S_ALL, H5P_DEFAULT, flags);
  H5Dclose(ds);

  const std::int64_t big[4] = {1, 2, 3, 5000000000LL};
  ds = H5Dcreate2(file, "big", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, big);
  H5Dclose(ds);

  H5Sclose(space);
  H5Tclose(boolean);
  H5Tclose(vstr);
  H5Sclose(scalar);
  H5Fclose(file);
}

TEST(Hdf5File, ReadsVariableLengthStringsAndBoolEnumsAsH5pyWritesThem) {
  const fs::path p = scratch();
  write_like_h5py(p);
  File f = File::open_read(p);
  EXPECT_EQ(f.read_string("/side"), "right");
  EXPECT_EQ(f.attr_string("/side", "source"), "meshes: a.stl + sphere");
  EXPECT_EQ(f.read_u8("/active").data, (std::vector<std::uint8_t>{1, 0, 0, 1}));
  // 5e9 does not fit an int32: refused, naming the element.
  const std::string msg = error_text([&] { f.read_i32("/big"); });
  EXPECT_NE(msg.find("'/big'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("5000000000"), std::string::npos) << msg;
}

TEST(Hdf5File, MissingDatasetNamesFileAndPath) {
  const fs::path p = scratch();
  {
    File f = File::create(p);
    f.write_scalar("/model/head_radius_mm", 24.0, "mm");
  }
  File f = File::open_read(p);
  const std::string msg = error_text([&] { f.read_f64("/model/joint_surface/area_mm2"); });
  EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("'/model/joint_surface/area_mm2' is missing"), std::string::npos) << msg;
  EXPECT_THROW(f.read_string("/nope"), coxa::InputError);
  EXPECT_THROW(f.read_i32("/model"), coxa::InputError);  // a group, not a dataset
}

TEST(Hdf5File, WrongTypeOrShapeIsAnInputError) {
  const fs::path p = scratch();
  {
    File f = File::create(p);
    f.write("/v", std::vector<double>{1.5, 2.5}, {2}, "mm");
    f.write_string("/s", "text");
  }
  File f = File::open_read(p);
  EXPECT_NE(error_text([&] { f.read_i32("/v"); }).find("expected integer"), std::string::npos);
  EXPECT_NE(error_text([&] { f.read_f64("/s"); }).find("expected floating point"),
            std::string::npos);
  EXPECT_THROW(f.read_string("/v"), coxa::InputError);
  EXPECT_NE(error_text([&] { f.read_scalar_f64("/v"); }).find("shape (2)"), std::string::npos);
}

TEST(Hdf5File, OpenReadRefusesTextAndMissingFiles) {
  const fs::path text = scratch(".txt");
  std::ofstream(text) << "vertices 1 2 3\nthis is not HDF5\n";
  const std::string msg = error_text([&] { File::open_read(text); });
  EXPECT_NE(msg.find(text.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not an HDF5 file"), std::string::npos) << msg;

  const fs::path missing = scratch(".absent.h5");
  const std::string msg2 = error_text([&] { File::open_read(missing); });
  EXPECT_NE(msg2.find("does not exist"), std::string::npos) << msg2;
}

TEST(Hdf5File, WrongValueCountIsAnIoError) {
  File f = File::create(scratch());
  EXPECT_THROW(f.write("/a", std::vector<double>{1, 2, 3}, {2, 2}, "mm"), coxa::IoError);
  EXPECT_THROW(f.write_slab("/absent", std::vector<float>{1}, {0}, {1}), coxa::IoError);
  EXPECT_THROW(f.set_attr("/absent", "units", "mm"), coxa::IoError);
  // A dataset never replaces a group (and what is below it).
  f.write_scalar("/g/x", 2.0, "mm");
  EXPECT_THROW(f.write_scalar("/g", 1.0, "mm"), coxa::IoError);
  EXPECT_THROW(f.write_scalar("/g/x/y", 1.0, "mm"), coxa::IoError);
  EXPECT_EQ(f.read_scalar_f64("/g/x"), 2.0);
}

TEST(Hdf5File, ChunkedCompressedFloat32FilledBySlabs) {
  const fs::path p = scratch();
  const hsize na = 3, nl = 4, m = 50;
  auto value = [](hsize i, hsize j, hsize k) { return float(i * 1000 + j * 100) + 0.25f * k; };
  {
    File f = File::create(p);
    f.create_f32("/sweep/pressure_mpa", {na, nl, m}, "MPa", {{1, 1, m}, 6});
    // Rows written out of order, one pose at a time, plus one 2-pose slab at the end.
    for (hsize i = 0; i < na; ++i) {
      for (hsize j = 0; j + 1 < nl; ++j) {
        std::vector<float> row(m);
        for (hsize k = 0; k < m; ++k) row[k] = value(na - 1 - i, j, k);
        f.write_slab("/sweep/pressure_mpa", row, {na - 1 - i, j, 0}, {1, 1, m});
      }
    }
    std::vector<float> last;
    for (hsize i = 1; i < na; ++i)
      for (hsize k = 0; k < m; ++k) last.push_back(value(i, nl - 1, k));
    f.write_slab("/sweep/pressure_mpa", last, {1, nl - 1, 0}, {na - 1, 1, m});
    EXPECT_THROW(f.write_slab("/sweep/pressure_mpa", std::vector<float>(m), {0, nl, 0}, {1, 1, m}),
                 coxa::IoError);  // beyond the end
  }
  File f = File::open_read(p);
  const auto a = f.read_f64("/sweep/pressure_mpa");
  ASSERT_EQ(a.dims, (std::vector<hsize>{na, nl, m}));
  EXPECT_EQ(f.attr_string("/sweep/pressure_mpa", "units"), "MPa");
  for (hsize i = 0; i < na; ++i)
    for (hsize j = 0; j < nl; ++j)
      for (hsize k = 0; k < m; ++k) {
        // (0, nl-1) was never written: HDF5's fill value 0.
        const float want = (i == 0 && j == nl - 1) ? 0.0f : value(i, j, k);
        ASSERT_EQ(a.data[(i * nl + j) * m + k], want) << i << "," << j << "," << k;
      }

  // The storage really is chunked (1,1,m) with shuffle + deflate.
  hid_t file = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t ds = H5Dopen2(file, "/sweep/pressure_mpa", H5P_DEFAULT);
  hid_t dcpl = H5Dget_create_plist(ds);
  hsize_t chunk[3] = {0, 0, 0};
  EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
  EXPECT_EQ(H5Pget_chunk(dcpl, 3, chunk), 3);
  EXPECT_EQ(chunk[0], 1u);
  EXPECT_EQ(chunk[1], 1u);
  EXPECT_EQ(chunk[2], m);
  EXPECT_EQ(H5Pget_nfilters(dcpl), 2);
  unsigned flags = 0;
  EXPECT_GE(
      H5Pget_filter_by_id2(dcpl, H5Z_FILTER_SHUFFLE, &flags, nullptr, nullptr, 0, nullptr, nullptr),
      0);
  EXPECT_GE(
      H5Pget_filter_by_id2(dcpl, H5Z_FILTER_DEFLATE, &flags, nullptr, nullptr, 0, nullptr, nullptr),
      0);
  H5Pclose(dcpl);
  H5Dclose(ds);
  H5Fclose(file);
}

TEST(Hdf5File, ChunkLargerThanDataIsClampedAndZeroLengthWrites) {
  const fs::path p = scratch();
  {
    File f = File::create(p);
    f.write("/c", std::vector<double>{1, 2, 3}, {3}, "mm", {{1000}, 4});
    f.write("/empty", std::vector<double>{}, {0, 3}, "mm", {{16, 3}, 4});
  }
  File f = File::open_read(p);
  EXPECT_EQ(f.read_f64("/c").data, (std::vector<double>{1, 2, 3}));
  const auto e = f.read_f64("/empty");
  EXPECT_EQ(e.dims, (std::vector<hsize>{0, 3}));
  EXPECT_TRUE(e.data.empty());
}

TEST(Hdf5File, AtomicPathFileAppearsOnlyOnCommit) {
  const fs::path final_path = scratch();
  coxa::h5::AtomicPath out(final_path);
  EXPECT_EQ(out.final_path(), final_path);
  EXPECT_EQ(out.temp().parent_path(), final_path.parent_path());
  EXPECT_NE(out.temp(), final_path);
  {
    File f = File::create(out.temp());
    f.write_scalar("/x", 3.5, "mm");
  }
  EXPECT_TRUE(fs::exists(out.temp()));
  EXPECT_FALSE(fs::exists(final_path));
  out.commit();
  EXPECT_TRUE(fs::exists(final_path));
  EXPECT_FALSE(fs::exists(out.temp()));
  EXPECT_EQ(File::open_read(final_path).read_scalar_f64("/x"), 3.5);
  coxa::h5::AtomicPath other(final_path);
  EXPECT_NE(other.temp(), out.temp());  // the counter keeps temporaries apart
}

TEST(Hdf5File, AtomicPathAbandonedByExceptionLeavesNothing) {
  const fs::path final_path = scratch();
  fs::path temp;
  try {
    coxa::h5::AtomicPath out(final_path);
    temp = out.temp();
    File f = File::create(out.temp());
    f.write_scalar("/x", 1.0, "mm");
    throw std::runtime_error("the analysis failed halfway");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(temp.empty());
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_FALSE(fs::exists(final_path));
}

TEST(Hdf5File, AtomicPathCommitWithoutTempIsAnIoError) {
  const fs::path final_path = scratch();
  coxa::h5::AtomicPath out(final_path);
  EXPECT_THROW(out.commit(), coxa::IoError);
  EXPECT_FALSE(fs::exists(final_path));
}

}  // namespace
