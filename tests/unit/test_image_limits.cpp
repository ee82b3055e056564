// The CT readers' header limits (src/imaging/image_limits.hpp) and the per-slice DICOM
// consistency checks (#16 part C): each header below is refused with an InputError naming the
// quantity, its value and the allowed range, before the voxels are allocated, and the bounds
// themselves are accepted.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "coxa/ct_io.hpp"
#include "coxa/error.hpp"
#include "imaging/image_limits.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(COXA_TEST_TMP_DIR) / "image_limits" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

coxa::HuVolume small_volume(std::int64_t nx, std::int64_t ny, std::int64_t nz,
                            Eigen::Vector3d spacing_mm = Eigen::Vector3d(0.7, 0.8, 1.25)) {
  coxa::HuVolume v;
  v.geometry.dims = {nx, ny, nz};
  v.geometry.spacing_mm = spacing_mm;
  v.data.resize(static_cast<std::size_t>(v.geometry.voxel_count()));
  for (std::size_t n = 0; n < v.data.size(); ++n)
    v.data[n] = static_cast<std::int16_t>(-1000 + static_cast<int>(n % 2000));
  return v;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// Requires an InputError (exit 3) whose message holds every one of `words`.
void expect_refused(const fs::path& input, const std::vector<std::string>& words) {
  try {
    coxa::read_ct(input);
    ADD_FAILURE() << "expected coxa::InputError reading " << input;
  } catch (const coxa::InputError& e) {
    EXPECT_EQ(e.exit_code(), coxa::ExitCode::bad_input);
    const std::string message = e.what();
    for (const auto& w : words)
      EXPECT_NE(message.find(w), std::string::npos) << "lacks '" << w << "': " << message;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected coxa::InputError, got " << e.what();
  }
}

// The offset of the value of the explicit-VR element (group, element) with a 2-byte length
// (US, DS, ...), or of the 4-byte length itself for OB/OW (`long_length`).
std::size_t element_value(const std::string& bytes, std::uint16_t group, std::uint16_t element,
                          bool long_length = false) {
  char tag[4];
  std::memcpy(tag, &group, 2);
  std::memcpy(tag + 2, &element, 2);
  // The last match: group 0x0002 meta elements precede the data set.
  const std::size_t at = bytes.rfind(std::string(tag, 4));
  EXPECT_NE(at, std::string::npos) << std::hex << group << "," << element;
  (void)long_length;  // both layouts put the value (or its 4-byte length) 8 bytes in
  return at + 8;
}

void set_us(std::string& bytes, std::uint16_t group, std::uint16_t element, std::uint16_t value) {
  const std::size_t at = element_value(bytes, group, element);
  ASSERT_EQ(bytes.substr(at - 4, 2), "US");
  std::memcpy(bytes.data() + at, &value, 2);
}

// A 3-slice series of 128 x 128 pixels (32,768 pixel bytes each).
fs::path series_of_128(const std::string& name) {
  const fs::path folder = scratch(name) / "series";
  coxa::write_dicom_series(small_volume(128, 128, 3), folder);
  return folder;
}

}  // namespace

TEST(ImageLimits, NiftiSpacingOutsideTheBoundsIsRefusedBeforeReading) {
  const fs::path dir = scratch("nifti-spacing");
  coxa::write_nifti(small_volume(8, 8, 8), dir / "ct.nii");
  const std::string good = read_bytes(dir / "ct.nii");
  ASSERT_NO_THROW(coxa::read_ct(dir / "ct.nii"));
  // sform_code 0 (offset 254), pixdim[1] (offset 80) = 1e6 mm: the 6 GB case.
  for (const float pixdim : {1e6f, 1e-6f, 10.5f, 0.049f}) {
    std::string bytes = good;
    const std::int16_t zero = 0;
    std::memcpy(bytes.data() + 254, &zero, 2);
    std::memcpy(bytes.data() + 80, &pixdim, 4);
    write_bytes(dir / "bad.nii", bytes);
    SCOPED_TRACE(pixdim);
    expect_refused(dir / "bad.nii", {"voxel spacing along axis 0", "expected a voxel spacing of "
                                     "0.05 to 10 mm"});
  }
  // The bounds themselves are accepted.
  for (const double s : {coxa::imaging::kMinSpacingMm, coxa::imaging::kMaxSpacingMm}) {
    coxa::write_nifti(small_volume(4, 4, 4, Eigen::Vector3d::Constant(s)), dir / "edge.nii");
    EXPECT_NEAR(coxa::read_ct(dir / "edge.nii").hu.geometry.spacing_mm.x(), s, 1e-6 * s);
  }
}

TEST(ImageLimits, MetaImageSpacingAndDimensionsAreBounded) {
  const fs::path dir = scratch("mha");
  const auto header = [](const std::string& dims, const std::string& spacing) {
    return "ObjectType = Image\nNDims = 3\nDimSize = " + dims + "\nElementSpacing = " + spacing +
           "\nElementType = MET_SHORT\nElementDataFile = LOCAL\n";
  };
  write_bytes(dir / "tiny.mha", header("2 2 2", "1e-6 1 1") + std::string(16, '\0'));
  expect_refused(dir / "tiny.mha", {"ElementSpacing[0] is 1e-06 mm", "0.05 to 10 mm"});
  write_bytes(dir / "huge.mha", header("2 2 2", "1 1 10000") + std::string(16, '\0'));
  expect_refused(dir / "huge.mha", {"ElementSpacing[2] is 1e+04 mm", "0.05 to 10 mm"});
  // 20000 along one axis with a few bytes of data: refused from the header, not read.
  write_bytes(dir / "wide.mha", header("20000 2 2", "1 1 1") + std::string(16, '\0'));
  expect_refused(dir / "wide.mha", {"20000 along axis 0", "at most 16384 per axis"});
  // 16384 x 16384 x 16 = 2^32 voxels: within the per-axis bound, beyond the voxel count.
  write_bytes(dir / "many.mha", header("16384 16384 16", "1 1 1") + std::string(16, '\0'));
  expect_refused(dir / "many.mha", {"4294967296 voxels", "at most 2^31"});
}

TEST(ImageLimits, DicomPixelSpacingOutsideTheBoundsIsRefused) {
  const fs::path root = scratch("dicom-spacing");
  coxa::write_dicom_series(small_volume(8, 8, 3, Eigen::Vector3d(1e4, 1, 1)), root / "wide");
  expect_refused(root / "wide", {"PixelSpacing (0028,0030) column spacing is 1e+04 mm",
                                 "0.05 to 10 mm"});
  coxa::write_dicom_series(small_volume(8, 8, 3, Eigen::Vector3d(1, 1, 20)), root / "thick");
  expect_refused(root / "thick", {"slice spacing", "0.05 to 10 mm"});
}

TEST(ImageLimits, DicomSliceWithPartOfItsPixelDataIsRefused) {
  const fs::path folder = series_of_128("dicom-short");
  ASSERT_NO_THROW(coxa::read_ct(folder));
  const fs::path slice = folder / "IM0002.dcm";
  std::string bytes = read_bytes(slice);
  const std::size_t length_at = element_value(bytes, 0x7fe0, 0x0010, true);
  std::uint32_t length = 0;
  std::memcpy(&length, bytes.data() + length_at, 4);
  ASSERT_EQ(length, 32768u);
  // 1,000 of its 32,768 pixel bytes, the element and the file consistent with that.
  const std::uint32_t kept = 1000;
  std::memcpy(bytes.data() + length_at, &kept, 4);
  bytes.resize(length_at + 4 + kept);
  write_bytes(slice, bytes);
  expect_refused(folder, {"IM0002.dcm", "PixelData (7fe0,0010) holds 1000 bytes",
                          "128 x 128 x 2 x 1 = 32768"});
}

TEST(ImageLimits, DicomHugeRowsAndColumnsAreRefusedBeforeAllocating) {
  const fs::path folder = series_of_128("dicom-huge");
  for (const char* name : {"IM0001.dcm", "IM0002.dcm", "IM0003.dcm"}) {
    std::string bytes = read_bytes(folder / name);
    set_us(bytes, 0x0028, 0x0010, 65535);
    set_us(bytes, 0x0028, 0x0011, 65535);
    write_bytes(folder / name, bytes);
  }
  expect_refused(folder, {"Rows x Columns is 65535 x 65535", "at most 16384 per axis"});

  // 4096 x 4096 claimed over 32 KB of data: refused by the data length, not read as 100 MB.
  for (const char* name : {"IM0001.dcm", "IM0002.dcm", "IM0003.dcm"}) {
    std::string bytes = read_bytes(folder / name);
    set_us(bytes, 0x0028, 0x0010, 4096);
    set_us(bytes, 0x0028, 0x0011, 4096);
    write_bytes(folder / name, bytes);
  }
  expect_refused(folder, {"PixelData (7fe0,0010) holds 32768 bytes", "= 33554432"});
}

TEST(ImageLimits, DicomOnlyOneSampleOf8Or16Bits) {
  const fs::path folder = series_of_128("dicom-bits");
  const fs::path slice = folder / "IM0003.dcm";
  const std::string good = read_bytes(slice);
  std::string bytes = good;
  set_us(bytes, 0x0028, 0x0100, 32);
  write_bytes(slice, bytes);
  expect_refused(folder, {"IM0003.dcm", "BitsAllocated (0028,0100) is 32", "expected 16 (or 8)"});

  bytes = good;
  set_us(bytes, 0x0028, 0x0002, 3);
  write_bytes(slice, bytes);
  expect_refused(folder, {"IM0003.dcm", "SamplesPerPixel (0028,0002) is 3", "expected 1"});
}
