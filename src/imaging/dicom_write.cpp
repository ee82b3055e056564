// write_dicom_series: one CT Image Storage file per slice, built element by element (explicit
// VR little endian) so that every geometry value is written at full DS precision and no GDCM
// default (Secondary Capture class, fresh UIDs per file) sneaks in.
#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmFileMetaInformation.h>
#include <gdcmTag.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDGenerator.h>
#include <gdcmVR.h>
#include <gdcmWriter.h>

#include <Eigen/Geometry>  // cross()
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "imaging/imaging_detail.hpp"
#include "io/disk_space.hpp"

namespace coxa {
namespace imaging {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCtImageStorage = "1.2.840.10008.5.1.4.1.1.2";

// DICOM values have even lengths: text is padded with a space, UIDs with a NUL.
void put_text(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, gdcm::VR vr,
              std::string value) {
  if (value.size() % 2 == 1) value += vr == gdcm::VR::UI ? '\0' : ' ';
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  de.SetByteValue(value.data(), static_cast<std::uint32_t>(value.size()));
  ds.Replace(de);
}

void put_us(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, std::uint16_t value) {
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::US);
  de.SetByteValue(reinterpret_cast<const char*>(&value), 2);
  ds.Replace(de);
}

// A DS value: the most precise decimal that fits DICOM's 16 characters.
std::string ds_number(double value) {
  char buffer[32];
  for (int precision = 15; precision > 0; --precision) {
    const int length = std::snprintf(buffer, sizeof buffer, "%.*g", precision, value + 0.0);
    if (length > 0 && length <= 16) return buffer;
  }
  return "0";
}

std::string ds_list(std::initializer_list<double> values) {
  std::string out;
  for (const double v : values) {
    if (!out.empty()) out += '\\';
    out += ds_number(v);
  }
  return out;
}

std::string uid_or_new(const std::string& given, const char* name, const fs::path& folder) {
  if (given.empty()) {
    gdcm::UIDGenerator generator;
    return generator.Generate();
  }
  if (!gdcm::UIDGenerator::IsValid(given.c_str())) {
    fail_write(folder, std::string(name) + " '" + given + "' is not a valid DICOM UID");
  }
  return given;
}

// The elements every slice shares.
gdcm::DataSet common_elements(const HuVolume& volume, const DicomWriteOptions& o,
                              const std::string& study_uid, const std::string& series_uid,
                              const std::string& frame_uid) {
  const auto& g = volume.geometry;
  gdcm::DataSet ds;
  using gdcm::VR;
  put_text(ds, 0x0008, 0x0005, VR::CS, "ISO_IR 192");  // UTF-8
  put_text(ds, 0x0008, 0x0008, VR::CS, "DERIVED\\SECONDARY\\AXIAL");
  put_text(ds, 0x0008, 0x0016, VR::UI, kCtImageStorage);
  put_text(ds, 0x0008, 0x0020, VR::DA, "");
  put_text(ds, 0x0008, 0x0030, VR::TM, "");
  put_text(ds, 0x0008, 0x0050, VR::SH, "");
  put_text(ds, 0x0008, 0x0060, VR::CS, o.modality);
  put_text(ds, 0x0008, 0x0070, VR::LO, "coxa");
  if (!o.institution_name.empty()) put_text(ds, 0x0008, 0x0080, VR::LO, o.institution_name);
  put_text(ds, 0x0008, 0x0090, VR::PN, "");
  put_text(ds, 0x0008, 0x103e, VR::LO, o.series_description);
  put_text(ds, 0x0010, 0x0010, VR::PN, o.patient_name);
  put_text(ds, 0x0010, 0x0020, VR::LO, o.patient_id);
  if (!o.patient_birth_date.empty()) put_text(ds, 0x0010, 0x0030, VR::DA, o.patient_birth_date);
  put_text(ds, 0x0010, 0x0040, VR::CS, "");
  put_text(ds, 0x0018, 0x0050, VR::DS, ds_number(g.spacing_mm(2)));
  put_text(ds, 0x0018, 0x0060, VR::DS, "");
  put_text(ds, 0x0018, 0x0088, VR::DS, ds_number(g.spacing_mm(2)));
  put_text(ds, 0x0018, 0x1120, VR::DS, ds_number(o.gantry_tilt_deg));
  put_text(ds, 0x0020, 0x000d, VR::UI, study_uid);
  put_text(ds, 0x0020, 0x000e, VR::UI, series_uid);
  put_text(ds, 0x0020, 0x0010, VR::SH, "");
  put_text(ds, 0x0020, 0x0011, VR::IS, "1");
  put_text(ds, 0x0020, 0x0012, VR::IS, "1");
  const Eigen::Vector3d row = g.direction.col(0), column = g.direction.col(1);
  put_text(ds, 0x0020, 0x0037, VR::DS,
           ds_list({row(0), row(1), row(2), column(0), column(1), column(2)}));
  put_text(ds, 0x0020, 0x0052, VR::UI, frame_uid);
  put_text(ds, 0x0020, 0x1040, VR::LO, "");
  put_us(ds, 0x0028, 0x0002, 1);
  put_text(ds, 0x0028, 0x0004, VR::CS, "MONOCHROME2");
  put_us(ds, 0x0028, 0x0010, static_cast<std::uint16_t>(g.dims[1]));
  put_us(ds, 0x0028, 0x0011, static_cast<std::uint16_t>(g.dims[0]));
  // PixelSpacing is (between rows, between columns) = (along j, along i).
  put_text(ds, 0x0028, 0x0030, VR::DS, ds_list({g.spacing_mm(1), g.spacing_mm(0)}));
  put_us(ds, 0x0028, 0x0100, 16);
  put_us(ds, 0x0028, 0x0101, 16);
  put_us(ds, 0x0028, 0x0102, 15);
  put_us(ds, 0x0028, 0x0103, 0);
  put_text(ds, 0x0028, 0x1050, VR::DS, "40");
  put_text(ds, 0x0028, 0x1051, VR::DS, "400");
  put_text(ds, 0x0028, 0x1052, VR::DS, ds_number(o.rescale_intercept));
  put_text(ds, 0x0028, 0x1053, VR::DS, ds_number(o.rescale_slope));
  put_text(ds, 0x0028, 0x1054, VR::LO, "HU");
  return ds;
}

void check_options(const HuVolume& volume, const DicomWriteOptions& o, const fs::path& folder) {
  check_volume_for_writing(volume, folder);
  const auto& g = volume.geometry;
  if (g.dims[0] > 65535 || g.dims[1] > 65535) {
    fail_write(folder, "slices of " + std::to_string(g.dims[0]) + " x " +
                           std::to_string(g.dims[1]) + " exceed DICOM's 65535 rows / columns");
  }
  if (!std::isfinite(o.rescale_slope) || o.rescale_slope == 0 ||
      !std::isfinite(o.rescale_intercept) || !std::isfinite(o.gantry_tilt_deg)) {
    fail_write(folder, "rescale slope " + short_number(o.rescale_slope) + " / intercept " +
                           short_number(o.rescale_intercept) +
                           "; expected a finite non-zero slope and a finite intercept");
  }
  // Why: DICOM puts the slice stack along row x column; a sheared k axis cannot be written.
  const Eigen::Vector3d normal = g.direction.col(0).cross(g.direction.col(1));
  if (std::abs(std::abs(normal.dot(g.direction.col(2))) - 1.0) > 1e-6) {
    fail_write(folder,
               "the k axis is not perpendicular to the slices; expected an orthogonal grid");
  }
}

// The target must be new or an empty folder; a non-empty one is never overwritten.
void check_target(const fs::path& folder) {
  std::error_code ec;
  const auto status = fs::status(folder, ec);
  if (!fs::exists(status)) return;
  if (!fs::is_directory(status)) fail_write(folder, "the path exists and is not a folder");
  if (!fs::is_empty(folder, ec) || ec) {
    fail_write(folder, "the folder exists and is not empty; expected a new or empty folder");
  }
}

// Writes `bytes` to `file`, checking every step (a full disk fails at fwrite or fclose).
void write_bytes(const fs::path& file, const fs::path& folder, const std::string& bytes) {
  std::FILE* out = std::fopen(file.c_str(), "wb");
  if (out == nullptr)
    fail_write(folder, "cannot create '" + file.filename().string() + "': " + std::strerror(errno));
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), out) == bytes.size();
  const int write_errno = errno;
  const bool closed = std::fclose(out) == 0;
  if (written && closed) return;
  const int saved = written ? errno : write_errno;
  if (auto full = out_of_space_text(folder.parent_path(), saved))
    fail_write(folder, *full + " (writing '" + file.filename().string() + "')");
  fail_write(folder, "cannot write '" + file.filename().string() + "': " + std::strerror(saved));
}

void write_slice(const fs::path& file, const fs::path& folder, const gdcm::DataSet& common,
                 const HuVolume& volume, std::int64_t k, const DicomWriteOptions& o,
                 std::vector<std::uint16_t>& pixels) {
  const auto& g = volume.geometry;
  // Why a memory stream: GDCM aborts on an assertion when its own file stream fails (a full
  // disk, issue #16); coxa writes the bytes itself and reports the failure.
  std::ostringstream encoded;
  gdcm::Writer writer;
  writer.SetStream(encoded);
  gdcm::File& dicom = writer.GetFile();
  dicom.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  gdcm::DataSet& ds = dicom.GetDataSet();
  ds = common;
  gdcm::UIDGenerator generator;
  put_text(ds, 0x0008, 0x0018, gdcm::VR::UI, generator.Generate());
  put_text(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(k + 1));
  const Eigen::Vector3d position = g.to_lps(Eigen::Vector3d(0, 0, static_cast<double>(k)));
  put_text(ds, 0x0020, 0x0032, gdcm::VR::DS, ds_list({position(0), position(1), position(2)}));
  const Eigen::Vector3d normal = g.direction.col(0).cross(g.direction.col(1));
  put_text(ds, 0x0020, 0x1041, gdcm::VR::DS, ds_number(normal.dot(position)));

  const std::size_t count = static_cast<std::size_t>(g.dims[0] * g.dims[1]);
  const std::int16_t* hu = volume.data.data() + static_cast<std::size_t>(k) * count;
  const double inverse_slope = 1.0 / o.rescale_slope;
  for (std::size_t n = 0; n < count; ++n) {
    const double stored = std::nearbyint((hu[n] - o.rescale_intercept) * inverse_slope);
    pixels[n] = static_cast<std::uint16_t>(std::clamp(stored, 0.0, 65535.0));
  }
  gdcm::DataElement pixel_data(gdcm::Tag(0x7fe0, 0x0010));
  pixel_data.SetVR(gdcm::VR::OW);
  pixel_data.SetByteValue(reinterpret_cast<const char*>(pixels.data()),
                          static_cast<std::uint32_t>(count * sizeof(std::uint16_t)));
  ds.Replace(pixel_data);
  if (!writer.Write())
    fail_write(folder, "GDCM could not encode '" + file.filename().string() + "'");
  write_bytes(file, folder, encoded.str());
}

}  // namespace
}  // namespace imaging

void write_dicom_series(const HuVolume& volume, const std::filesystem::path& folder,
                        const DicomWriteOptions& options) {
  namespace fs = std::filesystem;
  imaging::check_options(volume, options, folder);
  imaging::check_target(folder);
  gdcm::Trace::SetWarning(false);
  const std::string study_uid = imaging::uid_or_new(options.study_uid, "study_uid", folder);
  const std::string series_uid = imaging::uid_or_new(options.series_uid, "series_uid", folder);
  const std::string frame_uid = imaging::uid_or_new("", "frame_of_reference_uid", folder);
  const gdcm::DataSet common =
      imaging::common_elements(volume, options, study_uid, series_uid, frame_uid);

  imaging::ensure_parent(folder);
  {
    // Refuse up front rather than fill the disk: pixel bytes plus a header per slice.
    constexpr std::uint64_t kHeaderBytesPerSlice = 4096;
    const auto& g = volume.geometry;
    const std::uint64_t bytes = static_cast<std::uint64_t>(g.dims[2]) *
        (static_cast<std::uint64_t>(g.dims[0] * g.dims[1]) * sizeof(std::uint16_t) + kHeaderBytesPerSlice);
    require_free_bytes(folder.parent_path(), bytes, "the DICOM series '" + folder.string() + "'");
  }
  AtomicPath target(folder);  // removes the half-written folder on any failure
  const fs::path temp = target.temp();
  std::error_code ec;
  fs::create_directories(temp, ec);
  if (ec) imaging::fail_write(folder, "cannot create the temp folder: " + ec.message());
  {
    const auto& g = volume.geometry;
    std::vector<std::uint16_t> pixels(static_cast<std::size_t>(g.dims[0] * g.dims[1]));
    const int digits = std::max<int>(4, static_cast<int>(std::to_string(g.dims[2]).size()));
    for (std::int64_t k = 0; k < g.dims[2]; ++k) {
      std::string number = std::to_string(k + 1);
      number.insert(0, static_cast<std::size_t>(digits) - number.size(), '0');
      imaging::write_slice(temp / ("IM" + number + ".dcm"), folder, common, volume, k, options,
                           pixels);
    }
  }
  // rename(2) replaces an empty folder, which check_target allowed.
  target.commit();
}

}  // namespace coxa
