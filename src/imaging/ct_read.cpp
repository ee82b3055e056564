// read_ct: picks the reader from what the path is, then checks what every format must satisfy.
#include <spdlog/spdlog.h>

#include <cctype>
#include <filesystem>
#include <string>

#include "imaging/imaging_detail.hpp"

namespace coxa {
namespace {

namespace fs = std::filesystem;

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lowercase(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// The limits downstream stages rely on, whatever the format: a real 3-D grid with a positive
// spacing and finite geometry.
void check_volume(const fs::path& input, const HuVolume& hu) {
  const auto& g = hu.geometry;
  const std::string size = std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) + " x " +
                           std::to_string(g.dims[2]);
  if (g.dims[0] < 2 || g.dims[1] < 2 || g.dims[2] < 2) {
    imaging::fail(input, "the volume is " + size + " voxels; expected at least 2 x 2 x 2");
  }
  for (int a = 0; a < 3; ++a) {
    imaging::check_spacing(input, "voxel spacing along axis " + std::to_string(a),
                           g.spacing_mm(a));
  }
  if (!g.origin_mm.allFinite() || !g.direction.allFinite()) {
    imaging::fail(input, "the volume origin or direction is not finite");
  }
  if (static_cast<std::int64_t>(hu.data.size()) != g.voxel_count()) {
    imaging::fail(input, "read " + std::to_string(hu.data.size()) + " voxels; expected " +
                             std::to_string(g.voxel_count()) + " (" + size + ")");
  }
}

}  // namespace

CtImage read_ct(const fs::path& input, const CtReadOptions& options) {
  std::error_code ec;
  const fs::file_status status = fs::status(input, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) {
    imaging::fail(input, "the path cannot be accessed: " + ec.message());
  }
  if (!fs::exists(status)) imaging::fail(input, "the path does not exist");

  CtImage image;
  const std::string name = lowercase(input.filename().string());
  if (fs::is_directory(status)) {
    image = imaging::read_dicom_folder(input, options);
  } else {
    if (options.series_uid) {
      // Why a warning, not an error: the UID is harmless here and scripts pass it uniformly.
      spdlog::warn("--series {} is ignored: {} is not a DICOM folder", *options.series_uid,
                   input.string());
    }
    if (ends_with(name, ".nii") || ends_with(name, ".nii.gz")) {
      image = imaging::read_nifti(input);
    } else if (ends_with(name, ".mha") || ends_with(name, ".mhd")) {
      image = imaging::read_metaimage(input);
    } else {
      std::string hint;
      if (ends_with(name, ".dcm") || ends_with(name, ".ima")) {
        hint = "; for DICOM pass the folder that holds the series, not one slice";
      }
      imaging::fail(input, "unknown CT input '" + input.filename().string() +
                               "'; expected a DICOM series folder, a NIfTI file (.nii, .nii.gz) "
                               "or a MetaImage file (.mha, .mhd)" +
                               hint);
    }
  }
  check_volume(input, image.hu);
  return image;
}

}  // namespace coxa
