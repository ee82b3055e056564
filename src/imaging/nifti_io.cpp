// NIfTI-1 single files (.nii, .nii.gz): reading (several voxel types, sform / qform / pixdim
// geometry, either byte order) and the int16 writer. NIfTI world coordinates are RAS; coxa's
// are LPS, so x and y of every affine change sign on the way in and out.
#include <zlib.h>

#include <Eigen/Geometry>
#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "imaging/imaging_detail.hpp"

namespace coxa {
namespace imaging {
namespace {

namespace fs = std::filesystem;

constexpr int kHeaderBytes = 348;
constexpr int kNifti2HeaderBytes = 540;
constexpr int kVoxOffset = 352;  // header + the 4-byte extension flag

// Byte offsets of the NIfTI-1 header fields used here.
enum Offset : int {
  off_sizeof_hdr = 0,
  off_dim = 40,
  off_datatype = 70,
  off_bitpix = 72,
  off_pixdim = 76,
  off_vox_offset = 108,
  off_scl_slope = 112,
  off_scl_inter = 116,
  off_xyzt_units = 123,
  off_descrip = 148,
  off_qform_code = 252,
  off_sform_code = 254,
  off_quatern_b = 256,
  off_qoffset_x = 268,
  off_srow_x = 280,
  off_magic = 344,
};

enum DataType : int {
  dt_uint8 = 2,
  dt_int16 = 4,
  dt_int32 = 8,
  dt_float32 = 16,
  dt_float64 = 64,
  dt_int8 = 256,
  dt_uint16 = 512,
  dt_uint32 = 768,
};

// Fixed-offset reads from the header, swapping bytes for a header of the other byte order.
class HeaderView {
 public:
  HeaderView(const unsigned char* bytes, bool swap) : bytes_(bytes), swap_(swap) {}

  template <typename T>
  T get(int offset) const {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, bytes_ + offset, sizeof(T));
    if (swap_) std::reverse(raw, raw + sizeof(T));
    T value;
    std::memcpy(&value, raw, sizeof(T));
    return value;
  }
  std::int16_t i16(int offset) const { return get<std::int16_t>(offset); }
  double f32(int offset) const { return get<float>(offset); }

 private:
  const unsigned char* bytes_;
  bool swap_;
};

int bytes_per_voxel(int datatype) {
  switch (datatype) {
    case dt_uint8:
    case dt_int8:
      return 1;
    case dt_int16:
    case dt_uint16:
      return 2;
    case dt_int32:
    case dt_uint32:
    case dt_float32:
      return 4;
    case dt_float64:
      return 8;
    default:
      return 0;
  }
}

// Reads exactly `size` bytes; false at the end of the data. Throws on a corrupt stream.
bool read_exact(const fs::path& path, gzFile file, unsigned char* out, std::size_t size) {
  while (size > 0) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::size_t>(size, 1u << 30));
    const int got = gzread(file, out, chunk);
    if (got < 0) {
      int code = 0;
      const char* message = gzerror(file, &code);
      fail(path, std::string("the compressed data is corrupt or truncated (") + message + ")");
    }
    if (got == 0) return false;
    out += got;
    size -= static_cast<std::size_t>(got);
  }
  return true;
}

// Why a class: gzclose must run on every exit, including the InputError ones.
class GzReader {
 public:
  explicit GzReader(const fs::path& path) : file_(gzopen(path.c_str(), "rb")) {
    if (file_ == nullptr) fail(path, std::string("cannot be opened: ") + std::strerror(errno));
    gzbuffer(file_, 1 << 18);
  }
  ~GzReader() { gzclose(file_); }
  GzReader(const GzReader&) = delete;
  GzReader& operator=(const GzReader&) = delete;
  gzFile get() const { return file_; }

 private:
  gzFile file_;
};

void convert_voxels(const fs::path& path, int datatype, const unsigned char* raw, std::size_t count,
                    bool swap, double slope, double inter, std::int16_t* out) {
  switch (datatype) {
    case dt_uint8:
      return stored_to_hu<std::uint8_t>(path, raw, count, swap, slope, inter, out);
    case dt_int8:
      return stored_to_hu<std::int8_t>(path, raw, count, swap, slope, inter, out);
    case dt_int16:
      return stored_to_hu<std::int16_t>(path, raw, count, swap, slope, inter, out);
    case dt_uint16:
      return stored_to_hu<std::uint16_t>(path, raw, count, swap, slope, inter, out);
    case dt_int32:
      return stored_to_hu<std::int32_t>(path, raw, count, swap, slope, inter, out);
    case dt_uint32:
      return stored_to_hu<std::uint32_t>(path, raw, count, swap, slope, inter, out);
    case dt_float32:
      return stored_to_hu<float>(path, raw, count, swap, slope, inter, out);
    case dt_float64:
      return stored_to_hu<double>(path, raw, count, swap, slope, inter, out);
    default:
      fail(path, "datatype " + std::to_string(datatype) + " is not supported");
  }
}

// The quaternion rotation of the qform (NIfTI-1 standard, nifti1.h).
Eigen::Matrix3d quaternion_rotation(double b, double c, double d) {
  const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + d * d)));
  Eigen::Matrix3d r;
  r << a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c), 2 * (b * c + a * d),
      a * a + c * c - b * b - d * d, 2 * (c * d - a * b), 2 * (b * d - a * c), 2 * (c * d + a * b),
      a * a + d * d - c * c - b * b;
  return r;
}

const Eigen::Matrix3d& ras_to_lps() {
  static const Eigen::Matrix3d flip = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  return flip;
}

// Geometry from sform (preferred: it is the scanner affine), else qform, else pixdim alone.
void read_geometry(const fs::path& path, const HeaderView& h, VolumeGeometry& g) {
  Eigen::Matrix3d axes_ras;
  Eigen::Vector3d origin_ras;
  const int sform_code = h.i16(off_sform_code), qform_code = h.i16(off_qform_code);
  const double pixdim[3] = {h.f32(off_pixdim + 4), h.f32(off_pixdim + 8), h.f32(off_pixdim + 12)};
  const char* what = "sform";
  if (sform_code > 0) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) axes_ras(r, c) = h.f32(off_srow_x + 16 * r + 4 * c);
      origin_ras(r) = h.f32(off_srow_x + 16 * r + 12);
    }
  } else {
    what = qform_code > 0 ? "qform" : "pixdim";
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(pixdim[a]) || pixdim[a] <= 0) {
        fail(path, "pixdim[" + std::to_string(a + 1) + "] is " + short_number(pixdim[a]) +
                       " mm; expected a positive voxel spacing");
      }
    }
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    origin_ras.setZero();
    double qfac = 1.0;
    if (qform_code > 0) {
      rotation = quaternion_rotation(h.f32(off_quatern_b), h.f32(off_quatern_b + 4),
                                     h.f32(off_quatern_b + 8));
      qfac = h.f32(off_pixdim) < 0 ? -1.0 : 1.0;
      for (int r = 0; r < 3; ++r) origin_ras(r) = h.f32(off_qoffset_x + 4 * r);
    }
    axes_ras = rotation * Eigen::Vector3d(pixdim[0], pixdim[1], qfac * pixdim[2]).asDiagonal();
  }
  if (!axes_ras.allFinite() || !origin_ras.allFinite()) {
    fail(path, std::string("the ") + what + " holds non-finite values; expected a valid affine");
  }
  split_axes(path, ras_to_lps() * axes_ras, what, g);
  for (int a = 0; a < 3; ++a) {
    check_spacing(path, std::string("the ") + what + " voxel spacing along axis " + std::to_string(a),
                  g.spacing_mm(a));
  }
  g.origin_mm = ras_to_lps() * origin_ras;
}

std::string header_text(const unsigned char* bytes, int offset, int size) {
  std::string text(reinterpret_cast<const char*>(bytes) + offset, static_cast<std::size_t>(size));
  text.resize(std::strlen(text.c_str()));
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

}  // namespace

CtImage read_nifti(const fs::path& path) {
  GzReader file(path);
  std::array<unsigned char, kHeaderBytes> header{};
  if (!read_exact(path, file.get(), header.data(), header.size())) {
    fail(path, "the file is truncated: it ends inside the 348-byte NIfTI-1 header");
  }
  std::int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, header.data(), 4);
  bool swap = false;
  if (sizeof_hdr != kHeaderBytes) {
    swap = static_cast<std::int32_t>(__builtin_bswap32(static_cast<std::uint32_t>(sizeof_hdr))) ==
           kHeaderBytes;
    if (!swap) {
      if (sizeof_hdr == kNifti2HeaderBytes ||
          __builtin_bswap32(static_cast<std::uint32_t>(sizeof_hdr)) == kNifti2HeaderBytes) {
        fail(path, "NIfTI-2 files are not supported; expected NIfTI-1 (convert with nibabel)");
      }
      fail(path,
           "header size is " + std::to_string(sizeof_hdr) + "; expected 348 (not a NIfTI-1 file)");
    }
  }
  if (std::memcmp(header.data() + off_magic, "n+1", 4) != 0) {
    if (std::memcmp(header.data() + off_magic, "ni1", 4) == 0) {
      fail(path, "is a .hdr/.img NIfTI pair header; expected a single-file NIfTI-1 (.nii)");
    }
    fail(path, "the NIfTI magic is not 'n+1'; expected a single-file NIfTI-1");
  }
  const HeaderView h(header.data(), swap);

  const int ndim = h.i16(off_dim);
  if (ndim < 3 || ndim > 7) {
    fail(path, "dim[0] is " + std::to_string(ndim) + "; expected a 3-D volume");
  }
  CtImage image;
  VolumeGeometry& g = image.hu.geometry;
  for (int a = 1; a <= ndim; ++a) {
    const int extent = h.i16(off_dim + 2 * a);
    if (a <= 3 && extent < 1) {
      fail(path,
           "dim[" + std::to_string(a) + "] is " + std::to_string(extent) + "; expected >= 1 voxel");
    }
    if (a > 3 && extent > 1) {
      fail(path, "dim[" + std::to_string(a) + "] is " + std::to_string(extent) +
                     "; expected a 3-D volume (a 4th dimension of 1 at most)");
    }
    if (a <= 3) g.dims[a - 1] = extent;
  }

  check_voxel_count(path, g);
  const int datatype = h.i16(off_datatype);
  const int bytes = bytes_per_voxel(datatype);
  if (bytes == 0) {
    fail(path, "datatype " + std::to_string(datatype) +
                   " is not supported; expected uint8, int8, int16, uint16, int32, uint32, "
                   "float32 or float64");
  }
  const double vox_offset = h.f32(off_vox_offset);
  if (!(vox_offset >= kHeaderBytes) || vox_offset > 1e9) {
    fail(path, "vox_offset is " + short_number(vox_offset) + "; expected >= 348");
  }
  double slope = h.f32(off_scl_slope), inter = h.f32(off_scl_inter);
  // Why: the standard says scl_slope 0 means "no scaling".
  if (slope == 0 || !std::isfinite(slope)) slope = 1.0;
  if (!std::isfinite(inter)) inter = 0.0;
  read_geometry(path, h, g);

  // Skip the extensions between the header and the voxels.
  std::vector<unsigned char> skip(static_cast<std::size_t>(vox_offset) - kHeaderBytes);
  if (!read_exact(path, file.get(), skip.data(), skip.size())) {
    fail(path, "the file is truncated: it ends before vox_offset " + short_number(vox_offset));
  }
  // Read and convert in chunks: the stored voxels never exist in memory all at once.
  const std::size_t count = static_cast<std::size_t>(g.voxel_count());
  const std::size_t chunk = std::min<std::size_t>(count, 1 << 20);
  std::vector<unsigned char> raw(chunk * static_cast<std::size_t>(bytes));
  image.hu.data.resize(count);
  for (std::size_t done = 0; done < count; done += chunk) {
    const std::size_t n = std::min(chunk, count - done);
    if (!read_exact(path, file.get(), raw.data(), n * static_cast<std::size_t>(bytes))) {
      int code = 0;
      const char* message = gzerror(file.get(), &code);
      fail(path, "the file is truncated: the voxel data is shorter than the " +
                     std::to_string(count * static_cast<std::size_t>(bytes)) + " bytes that " +
                     std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) + " x " +
                     std::to_string(g.dims[2]) + " voxels need" +
                     (code != Z_OK ? std::string(" (") + message + ")" : ""));
    }
    convert_voxels(path, datatype, raw.data(), n, swap, slope, inter, image.hu.data.data() + done);
  }
  // Reading on to the end makes zlib check the gzip trailer (CRC), catching a cut-off tail.
  unsigned char probe[64];
  if (gzread(file.get(), probe, sizeof probe) < 0) {
    int code = 0;
    const char* message = gzerror(file.get(), &code);
    fail(path, std::string("the compressed data is corrupt or truncated (") + message + ")");
  }

  CtMetadata& m = image.metadata;
  m.format = "nifti";
  m.series_description = header_text(header.data(), off_descrip, 80);
  m.rescale_slope = slope;
  m.rescale_intercept = inter;
  return image;
}

namespace {

template <typename T>
void put(std::vector<unsigned char>& buffer, int offset, T value) {
  std::memcpy(buffer.data() + offset, &value, sizeof(T));
}

// The 352-byte header (348 + an empty extension flag) for an int16 volume.
std::vector<unsigned char> make_header(const VolumeGeometry& g) {
  std::vector<unsigned char> h(kVoxOffset, 0);
  put<std::int32_t>(h, off_sizeof_hdr, kHeaderBytes);
  put<std::int16_t>(h, off_dim, 3);
  for (int a = 0; a < 3; ++a)
    put<std::int16_t>(h, off_dim + 2 * (a + 1), static_cast<std::int16_t>(g.dims[a]));
  for (int a = 4; a <= 7; ++a) put<std::int16_t>(h, off_dim + 2 * a, 1);
  put<std::int16_t>(h, off_datatype, dt_int16);
  put<std::int16_t>(h, off_bitpix, 16);

  // qform: a rotation plus qfac = -1 when the axes are left-handed in RAS.
  const Eigen::Matrix3d direction_ras = ras_to_lps() * g.direction;
  Eigen::Matrix3d rotation = direction_ras;
  float qfac = 1.0f;
  if (rotation.determinant() < 0) {
    qfac = -1.0f;
    rotation.col(2) = -rotation.col(2);
  }
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // NIfTI stores b, c, d with a >= 0 implied

  put<float>(h, off_pixdim, qfac);
  for (int a = 0; a < 3; ++a)
    put<float>(h, off_pixdim + 4 * (a + 1), static_cast<float>(g.spacing_mm(a)));
  put<float>(h, off_vox_offset, static_cast<float>(kVoxOffset));
  put<float>(h, off_scl_slope, 1.0f);
  put<float>(h, off_scl_inter, 0.0f);
  h[off_xyzt_units] = 2;  // NIFTI_UNITS_MM
  const char descrip[] = "coxa CT (HU)";
  std::memcpy(h.data() + off_descrip, descrip, sizeof descrip);
  put<std::int16_t>(h, off_qform_code, 1);  // NIFTI_XFORM_SCANNER_ANAT
  put<std::int16_t>(h, off_sform_code, 1);
  put<float>(h, off_quatern_b, static_cast<float>(q.x()));
  put<float>(h, off_quatern_b + 4, static_cast<float>(q.y()));
  put<float>(h, off_quatern_b + 8, static_cast<float>(q.z()));
  const Eigen::Vector3d origin_ras = ras_to_lps() * g.origin_mm;
  for (int r = 0; r < 3; ++r)
    put<float>(h, off_qoffset_x + 4 * r, static_cast<float>(origin_ras(r)));
  const Eigen::Matrix3d axes_ras = direction_ras * g.spacing_mm.asDiagonal();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      put<float>(h, off_srow_x + 16 * r + 4 * c, static_cast<float>(axes_ras(r, c)));
    put<float>(h, off_srow_x + 16 * r + 12, static_cast<float>(origin_ras(r)));
  }
  std::memcpy(h.data() + off_magic, "n+1", 4);
  return h;
}

void write_gz(const fs::path& temp, const fs::path& target,
              const std::vector<unsigned char>& header, const HuVolume& volume) {
  // Why level 1: CT compresses nearly as well as at level 6 and several times faster.
  gzFile file = gzopen(temp.c_str(), "wb1");
  if (file == nullptr)
    fail_write(target, std::string("cannot create the temp file: ") + std::strerror(errno));
  gzbuffer(file, 1 << 18);
  bool ok = gzwrite(file, header.data(), static_cast<unsigned>(header.size())) ==
            static_cast<int>(header.size());
  const auto* data = reinterpret_cast<const unsigned char*>(volume.data.data());
  std::size_t left = volume.data.size() * sizeof(std::int16_t);
  while (ok && left > 0) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::size_t>(left, 1u << 26));
    ok = gzwrite(file, data, chunk) == static_cast<int>(chunk);
    data += chunk;
    left -= chunk;
  }
  if (gzclose(file) != Z_OK || !ok) {
    fail_write(target, "the compressed write failed (disk full or unwritable folder?)");
  }
}

void write_plain(const fs::path& temp, const fs::path& target,
                 const std::vector<unsigned char>& header, const HuVolume& volume) {
  std::ofstream out(temp, std::ios::binary | std::ios::trunc);
  if (!out) fail_write(target, std::string("cannot create the temp file: ") + std::strerror(errno));
  out.write(reinterpret_cast<const char*>(header.data()),
            static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(volume.data.data()),
            static_cast<std::streamsize>(volume.data.size() * sizeof(std::int16_t)));
  out.close();
  if (!out) {
    fail_write(target, "the write failed (disk full or unwritable folder?)");
  }
}

}  // namespace
}  // namespace imaging

void write_nifti(const HuVolume& volume, const std::filesystem::path& path) {
  imaging::check_volume_for_writing(volume, path);
  for (int a = 0; a < 3; ++a) {
    if (volume.geometry.dims[a] > 32767) {
      imaging::fail_write(path, "dimension " + std::to_string(volume.geometry.dims[a]) +
                                    " exceeds NIfTI-1's limit of 32767");
    }
  }
  const auto header = imaging::make_header(volume.geometry);
  imaging::ensure_parent(path);
  AtomicPath target(path);  // removes the temporary on any failure
  const auto& temp = target.temp();
  std::string name = path.filename().string();
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (name.size() >= 3 && name.compare(name.size() - 3, 3, ".gz") == 0) {
    imaging::write_gz(temp, path, header, volume);
  } else {
    imaging::write_plain(temp, path, header, volume);
  }
  target.commit();
}

}  // namespace coxa
