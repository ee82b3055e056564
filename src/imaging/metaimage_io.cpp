// MetaImage (ITK's .mha with inline data, .mhd with a raw file beside it): reading of the
// scalar voxel types with optional zlib compression, and the uncompressed MET_SHORT writer.
// MetaImage geometry is already LPS. TransformMatrix follows ITK: its numbers, taken three at
// a time, are the directions of the i, j and k axes (the columns of the direction matrix).
#include <zlib.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "imaging/imaging_detail.hpp"

namespace coxa {
namespace imaging {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxHeaderLines = 1000;

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return {};
  const auto end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

std::string lowercase(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

struct MetaHeader {
  std::map<std::string, std::string> fields;  // key -> value, as written
  std::streamoff data_start = 0;              // first byte after the ElementDataFile line
};

MetaHeader read_header(const fs::path& path, std::ifstream& in) {
  MetaHeader header;
  std::string line;
  for (std::size_t n = 1; n <= kMaxHeaderLines && std::getline(in, line); ++n) {
    const std::string text = trim(line);
    if (text.empty()) continue;
    const auto equals = text.find('=');
    if (equals == std::string::npos) {
      fail(path, "header line " + std::to_string(n) + " is not 'Key = Value': '" +
                     text.substr(0, 60) + "'");
    }
    const std::string key = trim(text.substr(0, equals));
    header.fields[key] = trim(text.substr(equals + 1));
    // MetaIO requires ElementDataFile to be the last header field; the data follows it.
    if (key == "ElementDataFile") {
      header.data_start = in.tellg();
      return header;
    }
  }
  fail(path, "no ElementDataFile line in the header; expected a MetaImage header ending with it");
}

const std::string* field(const MetaHeader& h, std::initializer_list<const char*> keys) {
  for (const char* key : keys) {
    const auto it = h.fields.find(key);
    if (it != h.fields.end()) return &it->second;
  }
  return nullptr;
}

std::vector<double> numbers(const fs::path& path, const std::string& key, const std::string& text,
                            std::size_t expected) {
  std::vector<double> values;
  std::istringstream stream(text);
  std::string token;
  while (stream >> token) {
    double value = 0;
    const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
    if (result.ec != std::errc() || result.ptr != token.data() + token.size() ||
        !std::isfinite(value)) {
      fail(path, key + " = '" + text + "': '" + token + "' is not a finite number");
    }
    values.push_back(value);
  }
  if (values.size() != expected) {
    fail(path, key + " = '" + text + "' has " + std::to_string(values.size()) +
                   " numbers; expected " + std::to_string(expected));
  }
  return values;
}

bool flag(const MetaHeader& h, std::initializer_list<const char*> keys, bool fallback) {
  const std::string* value = field(h, keys);
  if (value == nullptr) return fallback;
  const std::string v = lowercase(*value);
  return v == "true" || v == "1" || v == "yes";
}

struct ElementType {
  int bytes = 0;
  char kind = 0;  // 'i' signed, 'u' unsigned, 'f' floating
};

ElementType element_type(const fs::path& path, const std::string& name) {
  static const std::map<std::string, ElementType> types = {
      {"MET_CHAR", {1, 'i'}},   {"MET_UCHAR", {1, 'u'}}, {"MET_SHORT", {2, 'i'}},
      {"MET_USHORT", {2, 'u'}}, {"MET_INT", {4, 'i'}},   {"MET_UINT", {4, 'u'}},
      {"MET_LONG", {4, 'i'}},   {"MET_ULONG", {4, 'u'}}, {"MET_FLOAT", {4, 'f'}},
      {"MET_DOUBLE", {8, 'f'}}};
  const auto it = types.find(name);
  if (it == types.end()) {
    fail(path, "ElementType '" + name +
                   "' is not supported; expected a scalar type (MET_SHORT, MET_USHORT, MET_UCHAR, "
                   "MET_INT, MET_FLOAT, MET_DOUBLE, ...)");
  }
  return it->second;
}

std::vector<unsigned char> read_bytes(const fs::path& path, const fs::path& data_file,
                                      std::streamoff start, std::size_t size) {
  std::ifstream in(data_file, std::ios::binary);
  if (!in) fail(path, "the data file '" + data_file.string() + "' cannot be opened");
  std::error_code ec;
  const auto file_size = fs::file_size(data_file, ec);
  if (ec || start < 0 || static_cast<std::uint64_t>(start) + size > file_size) {
    fail(path, "the voxel data in '" + data_file.filename().string() + "' is truncated: " +
                   std::to_string(size) + " bytes from byte " + std::to_string(start) +
                   " are needed but the file has " + std::to_string(ec ? 0 : file_size));
  }
  in.seekg(start);
  std::vector<unsigned char> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (static_cast<std::size_t>(in.gcount()) != size) {
    fail(path, "the voxel data in '" + data_file.filename().string() + "' is truncated: read " +
                   std::to_string(in.gcount()) + " of " + std::to_string(size) + " bytes");
  }
  return bytes;
}

// Inflates a zlib (or gzip) stream into exactly `size` bytes.
std::vector<unsigned char> inflate_exact(const fs::path& path, std::vector<unsigned char>& packed,
                                         std::size_t size) {
  std::vector<unsigned char> out(size);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) fail(path, "zlib cannot be initialised");
  zs.next_in = packed.data();
  zs.next_out = out.data();
  std::size_t in_left = packed.size(), out_left = size;
  int status = Z_OK;
  while (out_left > 0 && status == Z_OK) {
    const uInt in_chunk = static_cast<uInt>(std::min<std::size_t>(in_left, UINT_MAX));
    const uInt out_chunk = static_cast<uInt>(std::min<std::size_t>(out_left, UINT_MAX));
    zs.avail_in = in_chunk;
    zs.avail_out = out_chunk;
    status = inflate(&zs, Z_NO_FLUSH);
    in_left -= in_chunk - zs.avail_in;
    out_left -= out_chunk - zs.avail_out;
    if (status == Z_BUF_ERROR && in_left == 0) break;
  }
  inflateEnd(&zs);
  if (status != Z_OK && status != Z_STREAM_END && status != Z_BUF_ERROR) {
    fail(path, std::string("the compressed voxel data is corrupt (zlib: ") +
                   (zs.msg ? zs.msg : "error " + std::to_string(status)) + ")");
  }
  if (out_left > 0) {
    fail(path, "the compressed voxel data is truncated: it inflates to " +
                   std::to_string(size - out_left) + " of " + std::to_string(size) + " bytes");
  }
  return out;
}

void convert_voxels(const fs::path& path, const ElementType& type, const unsigned char* raw,
                    std::size_t count, bool swap, std::int16_t* out) {
  switch (type.bytes * 16 + type.kind) {
    case 1 * 16 + 'i':
      return stored_to_hu<std::int8_t>(path, raw, count, swap, 1, 0, out);
    case 1 * 16 + 'u':
      return stored_to_hu<std::uint8_t>(path, raw, count, swap, 1, 0, out);
    case 2 * 16 + 'i':
      return stored_to_hu<std::int16_t>(path, raw, count, swap, 1, 0, out);
    case 2 * 16 + 'u':
      return stored_to_hu<std::uint16_t>(path, raw, count, swap, 1, 0, out);
    case 4 * 16 + 'i':
      return stored_to_hu<std::int32_t>(path, raw, count, swap, 1, 0, out);
    case 4 * 16 + 'u':
      return stored_to_hu<std::uint32_t>(path, raw, count, swap, 1, 0, out);
    case 4 * 16 + 'f':
      return stored_to_hu<float>(path, raw, count, swap, 1, 0, out);
    case 8 * 16 + 'f':
      return stored_to_hu<double>(path, raw, count, swap, 1, 0, out);
    default:
      fail(path, "unsupported element size");
  }
}

// Uncompressed voxels, read and converted in chunks so that the stored values never exist in
// memory all at once.
void read_raw_voxels(const fs::path& path, const fs::path& data_file, std::streamoff start,
                     const ElementType& type, bool swap, std::vector<std::int16_t>& out) {
  std::ifstream in(data_file, std::ios::binary);
  if (!in) fail(path, "the data file '" + data_file.string() + "' cannot be opened");
  in.seekg(start);
  const std::size_t bytes = static_cast<std::size_t>(type.bytes);
  const std::size_t chunk = std::min<std::size_t>(out.size(), 1 << 20);
  std::vector<unsigned char> raw(chunk * bytes);
  for (std::size_t done = 0; done < out.size(); done += chunk) {
    const std::size_t n = std::min(chunk, out.size() - done);
    in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(n * bytes));
    if (static_cast<std::size_t>(in.gcount()) != n * bytes) {
      fail(path, "the voxel data in '" + data_file.filename().string() +
                     "' is truncated: it holds " +
                     std::to_string(done * bytes + static_cast<std::size_t>(in.gcount())) +
                     " of the " + std::to_string(out.size() * bytes) + " bytes expected");
    }
    convert_voxels(path, type, raw.data(), n, swap, out.data() + done);
  }
}

// MetaImage modality codes other than CT are refused; unknown / other are accepted.
std::string modality_of(const fs::path& path, const MetaHeader& h) {
  const std::string* value = field(h, {"Modality"});
  if (value == nullptr || *value == "MET_MOD_UNKNOWN" || *value == "MET_MOD_OTHER") return "";
  if (*value == "MET_MOD_CT") return "CT";
  fail(path, "Modality is '" + *value + "'; expected MET_MOD_CT (a CT scan)");
}

}  // namespace

CtImage read_metaimage(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot be opened: ") + std::strerror(errno));
  const MetaHeader h = read_header(path, in);

  if (const std::string* type = field(h, {"ObjectType"}); type && lowercase(*type) != "image") {
    fail(path, "ObjectType is '" + *type + "'; expected Image");
  }
  const std::string* ndims = field(h, {"NDims"});
  if (ndims == nullptr || trim(*ndims) != "3") {
    fail(path,
         "NDims is '" + (ndims ? *ndims : std::string("missing")) + "'; expected 3 (a 3-D volume)");
  }
  if (const std::string* channels = field(h, {"ElementNumberOfChannels"});
      channels && trim(*channels) != "1") {
    fail(path, "ElementNumberOfChannels is " + *channels + "; expected 1 (a scalar CT)");
  }
  if (!flag(h, {"BinaryData"}, true)) {
    fail(path, "BinaryData is False (text voxels); expected binary voxel data");
  }

  CtImage image;
  VolumeGeometry& g = image.hu.geometry;
  const std::string* dim_text = field(h, {"DimSize"});
  if (dim_text == nullptr) fail(path, "DimSize is missing; expected the voxel counts");
  const auto dims = numbers(path, "DimSize", *dim_text, 3);
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1 || dims[a] != std::floor(dims[a]) || dims[a] > 1e6) {
      fail(path, "DimSize = '" + *dim_text + "'; expected three positive integers");
    }
    g.dims[a] = static_cast<std::int64_t>(dims[a]);
  }
  check_voxel_count(path, g);
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();
  if (const std::string* text = field(h, {"TransformMatrix", "Rotation", "Orientation"})) {
    const auto m = numbers(path, "TransformMatrix", *text, 9);
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) direction(r, c) = m[3 * c + r];
    }
  }
  Eigen::Vector3d spacing(1, 1, 1);
  if (const std::string* text = field(h, {"ElementSpacing", "ElementSize"})) {
    const auto s = numbers(path, "ElementSpacing", *text, 3);
    spacing = Eigen::Vector3d(s[0], s[1], s[2]);
  }
  for (int a = 0; a < 3; ++a) {
    if (!(spacing(a) > 0)) {
      fail(path, "ElementSpacing[" + std::to_string(a) + "] is " + short_number(spacing(a)) +
                     " mm; expected a positive voxel spacing");
    }
  }
  // The direction columns must be unit vectors; split_axes also refuses shear.
  split_axes(path, direction, "TransformMatrix", g);
  g.spacing_mm = spacing;
  for (int a = 0; a < 3; ++a) {
    check_spacing(path, "ElementSpacing[" + std::to_string(a) + "]", spacing(a));
  }
  if (const std::string* text = field(h, {"Offset", "Position", "Origin"})) {
    const auto o = numbers(path, "Offset", *text, 3);
    g.origin_mm = Eigen::Vector3d(o[0], o[1], o[2]);
  }

  const std::string* type_text = field(h, {"ElementType"});
  if (type_text == nullptr) fail(path, "ElementType is missing; expected e.g. MET_SHORT");
  const ElementType type = element_type(path, *type_text);
  const bool swap = flag(h, {"BinaryDataByteOrderMSB", "ElementByteOrderMSB"}, false);
  const bool compressed = flag(h, {"CompressedData"}, false);
  const std::size_t count = static_cast<std::size_t>(g.voxel_count());
  const std::size_t size = count * static_cast<std::size_t>(type.bytes);

  const std::string data_name = h.fields.at("ElementDataFile");
  fs::path data_file = path;
  std::streamoff start = h.data_start;
  if (data_name != "LOCAL") {
    if (data_name == "LIST" || data_name.find('%') != std::string::npos) {
      fail(path, "ElementDataFile = " + data_name +
                     " (one file per slice) is not supported; expected LOCAL or one raw file");
    }
    data_file =
        fs::path(data_name).is_absolute() ? fs::path(data_name) : path.parent_path() / data_name;
    std::error_code ec;
    const auto file_size = fs::file_size(data_file, ec);
    if (ec) {
      fail(path, "the data file '" + data_file.string() + "' cannot be read: " + ec.message());
    }
    start = 0;
    if (const std::string* header_size = field(h, {"HeaderSize"})) {
      const double skip = numbers(path, "HeaderSize", *header_size, 1)[0];
      // HeaderSize = -1 means "the data is the last bytes of the file".
      start = skip < 0 ? static_cast<std::streamoff>(file_size) - static_cast<std::streamoff>(size)
                       : static_cast<std::streamoff>(skip);
      if (start < 0) start = 0;
    }
  }

  image.hu.data.resize(count);
  if (compressed) {
    std::size_t packed_size = 0;
    if (const std::string* text = field(h, {"CompressedDataSize"})) {
      const double declared = numbers(path, "CompressedDataSize", *text, 1)[0];
      if (declared < 0) {
        fail(path, "CompressedDataSize is " + *text + "; expected a byte count >= 0");
      }
      packed_size = static_cast<std::size_t>(declared);
    } else {
      std::error_code ec;
      const auto file_size = fs::file_size(data_file, ec);
      if (ec || static_cast<std::streamoff>(file_size) < start) {
        fail(path, "the compressed voxel data cannot be located in '" + data_file.string() + "'");
      }
      packed_size = static_cast<std::size_t>(file_size) - static_cast<std::size_t>(start);
    }
    std::vector<unsigned char> packed = read_bytes(path, data_file, start, packed_size);
    const std::vector<unsigned char> raw = inflate_exact(path, packed, size);
    convert_voxels(path, type, raw.data(), count, swap, image.hu.data.data());
  } else {
    read_raw_voxels(path, data_file, start, type, swap, image.hu.data);
  }

  CtMetadata& m = image.metadata;
  m.format = "metaimage";
  m.modality = modality_of(path, h);
  return image;
}

namespace {

// ITK's AnatomicalOrientation code: per axis, the side the axis comes *from* ("RAI" for the
// identity in LPS). Informational only; readers take the geometry from TransformMatrix.
std::string orientation_code(const Eigen::Matrix3d& direction) {
  std::string code;
  for (int c = 0; c < 3; ++c) {
    int axis = 0;
    direction.col(c).cwiseAbs().maxCoeff(&axis);
    const bool positive = direction(axis, c) > 0;
    const char from[3][2] = {{'R', 'L'}, {'A', 'P'}, {'I', 'S'}};
    code += from[axis][positive ? 0 : 1];
  }
  return code;
}

std::string triple(const Eigen::Vector3d& v) {
  return exact_number(v(0)) + " " + exact_number(v(1)) + " " + exact_number(v(2));
}

void write_file(const fs::path& temp, const fs::path& target, const std::string& header,
                const HuVolume* volume) {
  std::ofstream out(temp, std::ios::binary | std::ios::trunc);
  if (!out) fail_write(target, std::string("cannot create the temp file: ") + std::strerror(errno));
  out << header;
  if (volume != nullptr) {
    out.write(reinterpret_cast<const char*>(volume->data.data()),
              static_cast<std::streamsize>(volume->data.size() * sizeof(std::int16_t)));
  }
  out.close();
  if (!out) {
    fail_write(target, "the write failed (disk full or unwritable folder?)");
  }
}

}  // namespace
}  // namespace imaging

void write_metaimage(const HuVolume& volume, const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  imaging::check_volume_for_writing(volume, path);
  const auto& g = volume.geometry;
  const bool detached = imaging::lowercase(path.extension().string()) == ".mhd";
  const fs::path raw_path = fs::path(path).replace_extension(".raw");

  std::ostringstream header;
  header << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         << "CompressedData = False\n"
         << "TransformMatrix = " << imaging::triple(g.direction.col(0)) << " "
         << imaging::triple(g.direction.col(1)) << " " << imaging::triple(g.direction.col(2))
         << "\nOffset = " << imaging::triple(g.origin_mm) << "\nCenterOfRotation = 0 0 0\n"
         << "AnatomicalOrientation = " << imaging::orientation_code(g.direction) << "\n"
         << "ElementSpacing = " << imaging::triple(g.spacing_mm) << "\n"
         << "DimSize = " << g.dims[0] << " " << g.dims[1] << " " << g.dims[2] << "\n"
         << "ElementType = MET_SHORT\n"
         << "ElementDataFile = " << (detached ? raw_path.filename().string() : "LOCAL") << "\n";

  if (detached) {
    // The raw file first, so a finished header never points at a missing or partial file.
    imaging::ensure_parent(path);
    AtomicPath raw(raw_path);
    imaging::write_file(raw.temp(), raw_path, "", &volume);
    raw.commit();
    AtomicPath target(path);
    imaging::write_file(target.temp(), path, header.str(), nullptr);
    target.commit();
  } else {
    imaging::ensure_parent(path);
    AtomicPath target(path);
    imaging::write_file(target.temp(), path, header.str(), &volume);
    target.commit();
  }
}

}  // namespace coxa
