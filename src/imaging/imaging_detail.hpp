// Internal to the CT readers and writers: one entry point per format plus the few helpers they
// share, so that every reader words its errors the same way ("CT 'x.nii.gz': ...").
#pragma once

#include <Eigen/Core>
#include <Eigen/SVD>
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <system_error>
#include <type_traits>

#include "io/atomic_path.hpp"
#include "coxa/ct_io.hpp"
#include "coxa/error.hpp"
#include "imaging/image_limits.hpp"

namespace coxa::imaging {

// The raw formats are read and written by memcpy of little-endian values.
static_assert(std::endian::native == std::endian::little,
              "coxa CT IO assumes a little-endian host");

// "CT 'path'", the prefix of every reader message.
inline std::string describe(const std::filesystem::path& path) {
  return "CT '" + path.string() + "'";
}

// Throws InputError("CT 'path': " + message).
[[noreturn]] inline void fail(const std::filesystem::path& path, const std::string& message) {
  throw InputError(describe(path) + ": " + message);
}

// Throws IoError for a failed write of `path`.
// Throws InputError naming `file` when an element header or value of the DICOM file runs past
// its end (before GDCM, which can abort the process on such files). dicom_structure.cpp.
void check_dicom_structure(const std::filesystem::path& file);

[[noreturn]] inline void fail_write(const std::filesystem::path& path, const std::string& message) {
  throw IoError("writing CT '" + path.string() + "': " + message);
}

// Per-format readers. They fill geometry, voxels and metadata; read_ct checks the common limits
// (at least 2 voxels per axis, positive finite spacing) afterwards.
CtImage read_dicom_folder(const std::filesystem::path& folder, const CtReadOptions& options);
CtImage read_nifti(const std::filesystem::path& path);
CtImage read_metaimage(const std::filesystem::path& path);

// Refuses dimensions beyond kMaxDimension per axis or kMaxVoxels in all (image_limits.hpp),
// before anything is allocated.
inline void check_voxel_count(const std::filesystem::path& path, const VolumeGeometry& g) {
  const std::string size = std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) +
                           " x " + std::to_string(g.dims[2]);
  for (int a = 0; a < 3; ++a) {
    if (g.dims[a] > kMaxDimension) {
      fail(path, "the header claims " + size + " voxels: " + std::to_string(g.dims[a]) +
                     " along axis " + std::to_string(a) + "; expected at most " +
                     std::to_string(kMaxDimension) + " per axis (a corrupt header?)");
    }
  }
  if (g.dims[0] * g.dims[1] * g.dims[2] > kMaxVoxels) {
    fail(path, "the header claims " + size + " = " +
                   std::to_string(g.dims[0] * g.dims[1] * g.dims[2]) +
                   " voxels; expected at most 2^31 = " + std::to_string(kMaxVoxels) +
                   " (4 GiB of HU; a corrupt header?)");
  }
}

// Rounds to the nearest integer and clamps into int16: HU beyond the int16 range only occur
// with unusual rescale values, and saturating keeps metal and air at the extremes.
inline std::int16_t clamp_hu(double hu) {
  if (std::isnan(hu)) return std::numeric_limits<std::int16_t>::min();
  const double rounded = std::round(hu);
  if (rounded <= std::numeric_limits<std::int16_t>::min())
    return std::numeric_limits<std::int16_t>::min();
  if (rounded >= std::numeric_limits<std::int16_t>::max())
    return std::numeric_limits<std::int16_t>::max();
  return static_cast<std::int16_t>(rounded);
}

// Stored voxel values of type T (little-endian, byte-swapped when `swap`) to HU = v * slope +
// inter. Integer data with integer rescale (nearly every CT) takes an exact integer path, which
// is several times faster than rounding doubles. Throws InputError for non-finite results.
template <typename T>
void stored_to_hu(const std::filesystem::path& path, const unsigned char* raw, std::size_t count,
                  bool swap, double slope, double inter, std::int16_t* out) {
  const auto load = [&](std::size_t n) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, raw + n * sizeof(T), sizeof(T));
    if (swap) std::reverse(bytes, bytes + sizeof(T));
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return value;
  };
  if constexpr (std::is_integral_v<T>) {
    if (std::is_same_v<T, std::int16_t> && !swap && slope == 1 && inter == 0) {
      std::memcpy(out, raw, count * sizeof(T));
      return;
    }
    if (slope == std::trunc(slope) && inter == std::trunc(inter) && std::abs(slope) < 1e6 &&
        std::abs(inter) < 1e9) {
      const auto m = static_cast<std::int64_t>(slope), b = static_cast<std::int64_t>(inter);
      for (std::size_t n = 0; n < count; ++n) {
        const std::int64_t hu = static_cast<std::int64_t>(load(n)) * m + b;
        out[n] = static_cast<std::int16_t>(std::clamp<std::int64_t>(hu, INT16_MIN, INT16_MAX));
      }
      return;
    }
  }
  for (std::size_t n = 0; n < count; ++n) {
    const double hu = static_cast<double>(load(n)) * slope + inter;
    if (!std::isfinite(hu)) {
      throw InputError(describe(path) + ": a voxel value is " + std::to_string(hu) +
                       "; expected finite Hounsfield units");
    }
    out[n] = clamp_hu(hu);
  }
}

// The shortest text that reads back as exactly `value` (MetaImage header numbers).
inline std::string exact_number(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value + 0.0);
  return std::string(buffer, result.ptr);
}

// A number for messages: at most `digits` significant digits ("1.25", "0.703").
inline std::string short_number(double value, int digits = 4) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value + 0.0,
                                    std::chars_format::general, digits);
  return std::string(buffer, result.ptr);
}

// Refuses a voxel spacing outside kMinSpacingMm..kMaxSpacingMm (image_limits.hpp). `what`
// names the header field ("pixdim[1]", "ElementSpacing[0]", "PixelSpacing (0028,0030)").
inline void check_spacing(const std::filesystem::path& path, const std::string& what,
                          double spacing_mm) {
  if (!std::isfinite(spacing_mm) || spacing_mm < kMinSpacingMm || spacing_mm > kMaxSpacingMm) {
    fail(path, what + " is " + short_number(spacing_mm) + " mm; expected a voxel spacing of " +
                   short_number(kMinSpacingMm) + " to " + short_number(kMaxSpacingMm) + " mm");
  }
}

// A position in mm for messages, to 0.01 mm over a scanner's range ("-403.25").
inline std::string position_number(double value) { return short_number(value, 7); }

// Largest |D^T D - I| entry: 0 for an orthonormal direction matrix.
inline double orthonormality_error(const Eigen::Matrix3d& direction) {
  return (direction.transpose() * direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

// The nearest orthonormal matrix (polar decomposition). File formats store directions in float
// or as rounded text; snapping them keeps to_index() an exact inverse of to_lps().
inline Eigen::Matrix3d nearest_orthonormal(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

// Splits an affine's 3x3 part (columns = axis vectors scaled by the spacing) into spacing and
// direction. Refuses zero-length axes and clearly sheared affines.
inline void split_axes(const std::filesystem::path& path, const Eigen::Matrix3d& axes,
                       const char* what, VolumeGeometry& geometry) {
  Eigen::Matrix3d direction;
  for (int c = 0; c < 3; ++c) {
    const double length = axes.col(c).norm();
    if (!std::isfinite(length) || length <= 0) {
      fail(path, std::string(what) + " axis " + std::to_string(c) + " has length " +
                     short_number(length) + " mm; expected a positive voxel spacing");
    }
    geometry.spacing_mm(c) = length;
    direction.col(c) = axes.col(c) / length;
  }
  const double error = orthonormality_error(direction);
  // Why 1e-3: float storage and rounded text leave ~1e-7; real shear is far larger.
  if (error > 1e-3) {
    fail(path, std::string(what) + " axes are not perpendicular (|D^T D - I| = " +
                   short_number(error) + "); expected an orthogonal voxel grid without shear");
  }
  geometry.direction = nearest_orthonormal(direction);
}

// Checks a volume handed to a writer: sizes, voxel count, finite geometry, orthonormal axes.
inline void check_volume_for_writing(const HuVolume& volume, const std::filesystem::path& path) {
  const auto& g = volume.geometry;
  for (int a = 0; a < 3; ++a) {
    if (g.dims[a] < 1)
      fail_write(path, "volume dimension " + std::to_string(a) + " is " +
                           std::to_string(g.dims[a]) + "; expected >= 1");
    if (!std::isfinite(g.spacing_mm(a)) || g.spacing_mm(a) <= 0) {
      fail_write(path, "voxel spacing " + short_number(g.spacing_mm(a)) +
                           " mm; expected positive and finite");
    }
  }
  if (static_cast<std::int64_t>(volume.data.size()) != g.voxel_count()) {
    fail_write(path, "volume holds " + std::to_string(volume.data.size()) + " voxels; expected " +
                         std::to_string(g.voxel_count()) + " for its dimensions");
  }
  if (!g.origin_mm.allFinite() || !g.direction.allFinite() ||
      orthonormality_error(g.direction) > 1e-5) {
    fail_write(path, "volume origin or direction is not finite and orthonormal");
  }
}

// Creates the parent folder of an output when it is missing (IoError naming the output).
inline void ensure_parent(const std::filesystem::path& target) {
  if (target.parent_path().empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(target.parent_path(), ec);
  if (ec) fail_write(target, "cannot create the parent folder: " + ec.message());
}

}  // namespace coxa::imaging
