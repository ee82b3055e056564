// PLY reading: ascii, binary_little_endian and binary_big_endian bodies; any element and
// property layout, keeping only vertex x/y/z and the face index lists.
#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "io/mesh_formats.hpp"

namespace coxa::mesh_io {
namespace {

enum class PlyType { int8, uint8, int16, uint16, int32, uint32, float32, float64 };
enum class PlyFormat { ascii, binary_le, binary_be };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;  // the item type for lists
  bool is_list = false;
  PlyType count_type = PlyType::uint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::ascii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
};

std::optional<PlyType> type_from_name(std::string_view name) {
  // Both the original names and the sized aliases (PLY 1.0 as written by VTK, Blender, ...).
  if (name == "char" || name == "int8") return PlyType::int8;
  if (name == "uchar" || name == "uint8") return PlyType::uint8;
  if (name == "short" || name == "int16") return PlyType::int16;
  if (name == "ushort" || name == "uint16") return PlyType::uint16;
  if (name == "int" || name == "int32") return PlyType::int32;
  if (name == "uint" || name == "uint32") return PlyType::uint32;
  if (name == "float" || name == "float32") return PlyType::float32;
  if (name == "double" || name == "float64") return PlyType::float64;
  return std::nullopt;
}

std::size_t type_size(PlyType type) {
  switch (type) {
    case PlyType::int8:
    case PlyType::uint8:
      return 1;
    case PlyType::int16:
    case PlyType::uint16:
      return 2;
    case PlyType::int32:
    case PlyType::uint32:
    case PlyType::float32:
      return 4;
    case PlyType::float64:
      return 8;
  }
  return 0;
}

bool is_integer(PlyType type) { return type != PlyType::float32 && type != PlyType::float64; }

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  TokenCursor cursor(line);
  for (std::string_view w = cursor.next(); !w.empty(); w = cursor.next()) words.push_back(w);
  return words;
}

PlyHeader parse_header(const std::filesystem::path& path, std::string_view bytes) {
  const auto header_error = [&](std::size_t line, const std::string& message) {
    fail(path, "PLY header line " + std::to_string(line) + ": " + message);
  };
  PlyHeader header;
  bool have_format = false;
  std::size_t pos = 0;
  for (std::size_t line_number = 1;; ++line_number) {
    const std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) {
      fail(path, "PLY header has no 'end_header' line; the file is truncated or not PLY");
    }
    std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::vector<std::string_view> words = split_words(line);

    if (line_number == 1) {
      if (words.size() != 1 || words[0] != "ply") {
        header_error(1, "starts with " + quote_token(line) + "; expected 'ply'");
      }
      continue;
    }
    if (words.empty() || words[0] == "comment" || words[0] == "obj_info") continue;
    if (words[0] == "end_header") break;
    if (words[0] == "format") {
      if (words.size() != 3) header_error(line_number, "expected 'format <type> <version>'");
      if (words[1] == "ascii") {
        header.format = PlyFormat::ascii;
      } else if (words[1] == "binary_little_endian") {
        header.format = PlyFormat::binary_le;
      } else if (words[1] == "binary_big_endian") {
        header.format = PlyFormat::binary_be;
      } else {
        header_error(line_number, "format " + quote_token(words[1]) +
                                      "; expected ascii, binary_little_endian or "
                                      "binary_big_endian");
      }
      have_format = true;
    } else if (words[0] == "element") {
      std::int64_t count = 0;
      if (words.size() != 3 || !parse_int(words[2], count) || count < 0) {
        header_error(line_number, quote_token(line) + "; expected 'element <name> <count>' " +
                                      "with a count >= 0");
      }
      header.elements.push_back({std::string(words[1]), static_cast<std::uint64_t>(count), {}});
    } else if (words[0] == "property") {
      if (header.elements.empty()) header_error(line_number, "property before any element");
      PlyProperty property;
      const bool list = words.size() >= 2 && words[1] == "list";
      if (list ? words.size() != 5 : words.size() != 3) {
        header_error(line_number, quote_token(line) + "; expected 'property <type> <name>' or " +
                                      "'property list <count type> <item type> <name>'");
      }
      const auto item_type = type_from_name(words[list ? 3 : 1]);
      if (!item_type) {
        header_error(line_number, "unknown property type " + quote_token(words[list ? 3 : 1]));
      }
      property.type = *item_type;
      property.is_list = list;
      property.name = std::string(words.back());
      if (list) {
        const auto count_type = type_from_name(words[2]);
        if (!count_type || !is_integer(*count_type)) {
          header_error(line_number, "list count type " + quote_token(words[2]) +
                                        "; expected an integer type such as uchar or int");
        }
        property.count_type = *count_type;
      }
      header.elements.back().properties.push_back(property);
    } else {
      header_error(line_number, "unknown keyword " + quote_token(words[0]) +
                                    "; expected format, element, property, comment or "
                                    "end_header");
    }
  }
  if (!have_format) fail(path, "PLY header has no 'format' line");
  header.body_offset = pos;
  return header;
}

// Reads one value at a time from the body in any of the three encodings.
class BodyReader {
 public:
  BodyReader(const std::filesystem::path& path, std::string_view bytes, const PlyHeader& header)
      : path_(path),
        bytes_(bytes),
        format_(header.format),
        body_offset_(header.body_offset),
        pos_(header.body_offset),
        tokens_(bytes, header.body_offset) {}

  // Where the reader is, for truncation messages ("element 'vertex' 5 of 8").
  void locate(const PlyElement& element, std::uint64_t index) {
    element_ = &element;
    index_ = index;
  }

  double real(PlyType type) {
    if (format_ == PlyFormat::ascii) {
      const std::string_view token = next_token();
      double value = 0.0;
      if (!parse_double(token, value)) garbled(token, "a number");
      return value;
    }
    const char* p = take(type_size(type));
    switch (type) {
      case PlyType::float32:
        return std::bit_cast<float>(load<std::uint32_t>(p));
      case PlyType::float64:
        return std::bit_cast<double>(load<std::uint64_t>(p));
      default:
        return static_cast<double>(binary_integer(type, p));
    }
  }

  std::int64_t integer(PlyType type) {
    if (format_ == PlyFormat::ascii) {
      const std::string_view token = next_token();
      std::int64_t value = 0;
      if (!parse_int(token, value)) garbled(token, "an integer");
      return value;
    }
    return binary_integer(type, take(type_size(type)));
  }

  void skip(PlyType type) {
    if (format_ == PlyFormat::ascii) {
      next_token();
    } else {
      take(type_size(type));
    }
  }

  std::string where() const {
    return "element '" + element_->name + "' " + std::to_string(index_) + " of " +
           std::to_string(element_->count);
  }

 private:
  template <typename T>
  T load(const char* p) const {
    T value;
    std::memcpy(&value, p, sizeof value);
    const bool file_big = format_ == PlyFormat::binary_be;
    if (file_big != (std::endian::native == std::endian::big)) {
      if constexpr (sizeof(T) == 2) value = __builtin_bswap16(value);
      if constexpr (sizeof(T) == 4) value = __builtin_bswap32(value);
      if constexpr (sizeof(T) == 8) value = __builtin_bswap64(value);
    }
    return value;
  }

  std::int64_t binary_integer(PlyType type, const char* p) const {
    switch (type) {
      case PlyType::int8:
        return static_cast<std::int8_t>(*p);
      case PlyType::uint8:
        return static_cast<std::uint8_t>(*p);
      case PlyType::int16:
        return static_cast<std::int16_t>(load<std::uint16_t>(p));
      case PlyType::uint16:
        return load<std::uint16_t>(p);
      case PlyType::int32:
        return static_cast<std::int32_t>(load<std::uint32_t>(p));
      case PlyType::uint32:
        return load<std::uint32_t>(p);
      case PlyType::float32:
      case PlyType::float64:
        break;  // counts and indices are integer-typed (header check)
    }
    return 0;
  }

  const char* take(std::size_t size) {
    if (bytes_.size() - pos_ < size) {
      fail(path_, "PLY body ends inside " + where() + " (body has " +
                      std::to_string(bytes_.size() - body_offset_) +
                      " bytes); the file is truncated");
    }
    const char* p = bytes_.data() + pos_;
    pos_ += size;
    return p;
  }

  std::string_view next_token() {
    const std::string_view token = tokens_.next();
    if (token.empty()) {
      fail(path_, "PLY body ends at line " + std::to_string(tokens_.line()) + " inside " + where() +
                      "; the file is truncated");
    }
    return token;
  }

  [[noreturn]] void garbled(std::string_view token, const char* expected) {
    fail(path_, "PLY body line " + std::to_string(tokens_.line()) + " has " + quote_token(token) +
                    " in " + where() + "; expected " + expected);
  }

  const std::filesystem::path& path_;
  std::string_view bytes_;
  PlyFormat format_;
  std::size_t body_offset_;
  std::size_t pos_;
  TokenCursor tokens_;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
};

std::optional<std::size_t> find_property(const PlyElement& element, std::string_view name,
                                         bool is_list) {
  for (std::size_t i = 0; i < element.properties.size(); ++i) {
    if (element.properties[i].name == name && element.properties[i].is_list == is_list) return i;
  }
  return std::nullopt;
}

// Why cap reservations by the body size: a garbled count must produce an error message, not
// an attempt to allocate terabytes.
std::size_t safe_reserve(std::uint64_t count, std::size_t body_bytes) {
  return static_cast<std::size_t>(std::min<std::uint64_t>(count, body_bytes));
}

}  // namespace

TriangleMesh parse_ply(const std::filesystem::path& path, std::string_view bytes) {
  const PlyHeader header = parse_header(path, bytes);
  const PlyElement* vertex_element = nullptr;
  const PlyElement* face_element = nullptr;
  for (const PlyElement& element : header.elements) {
    if (element.name == "vertex" && !vertex_element) vertex_element = &element;
    if (element.name == "face" && !face_element) face_element = &element;
  }
  if (!vertex_element) fail(path, "PLY header declares no 'vertex' element");
  if (!face_element) fail(path, "PLY header declares no 'face' element; expected a surface");

  std::size_t xyz[3];
  for (int axis = 0; axis < 3; ++axis) {
    const char* name = axis == 0 ? "x" : axis == 1 ? "y" : "z";
    const auto index = find_property(*vertex_element, name, false);
    if (!index) fail(path, std::string("PLY vertex element has no scalar property '") + name + "'");
    xyz[axis] = *index;
  }
  auto indices = find_property(*face_element, "vertex_indices", true);
  if (!indices) indices = find_property(*face_element, "vertex_index", true);
  if (!indices) fail(path, "PLY face element has no list property 'vertex_indices'");
  if (!is_integer(face_element->properties[*indices].type)) {
    fail(path, "PLY face vertex_indices have a floating-point item type; expected int or uint");
  }
  if (vertex_element->count >
      static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
    fail(path, "PLY header promises " + std::to_string(vertex_element->count) +
                   " vertices; at most 2^31-1 are supported");
  }
  const auto vertex_count = static_cast<std::int64_t>(vertex_element->count);
  check_triangle_count(path, face_element->count);

  TriangleMesh mesh;
  const std::size_t body_bytes = bytes.size() - header.body_offset;
  mesh.vertices_mm.reserve(safe_reserve(vertex_element->count, body_bytes));
  mesh.triangles.reserve(safe_reserve(face_element->count, body_bytes));
  BodyReader reader(path, bytes, header);
  std::vector<std::int32_t> polygon;
  // Elements come in header order; anything but vertex and face (edges, materials) is skipped.
  for (const PlyElement& element : header.elements) {
    const bool is_vertex = &element == vertex_element;
    const bool is_face = &element == face_element;
    for (std::uint64_t item = 0; item < element.count; ++item) {
      reader.locate(element, item);
      double position[3] = {0.0, 0.0, 0.0};
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        if (!property.is_list) {
          if (is_vertex && (p == xyz[0] || p == xyz[1] || p == xyz[2])) {
            position[p == xyz[0] ? 0 : p == xyz[1] ? 1 : 2] = reader.real(property.type);
          } else {
            reader.skip(property.type);
          }
          continue;
        }
        const std::int64_t count = reader.integer(property.count_type);
        if (count < 0)
          fail(path, "PLY " + reader.where() + " has a list of length " + std::to_string(count) +
                         "; expected >= 0");
        if (!(is_face && p == *indices)) {
          for (std::int64_t k = 0; k < count; ++k) reader.skip(property.type);
          continue;
        }
        if (count < 3) {
          fail(path, "PLY " + reader.where() + " has " + std::to_string(count) +
                         " vertex indices; expected at least 3");
        }
        polygon.clear();
        for (std::int64_t k = 0; k < count; ++k) {
          const std::int64_t v = reader.integer(property.type);
          if (v < 0 || v >= vertex_count) {
            fail(path, "PLY " + reader.where() + " has vertex index " + std::to_string(v) +
                           "; expected [0, " + std::to_string(vertex_count) + ")");
          }
          polygon.push_back(static_cast<std::int32_t>(v));
        }
        // Fan triangulation: exact for the convex polygons that mesh exporters write.
        for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
          mesh.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
        }
      }
      if (is_vertex) {
        if (!all_finite(position[0], position[1], position[2])) {
          std::ostringstream msg;
          msg << "PLY vertex " << item << " is (" << position[0] << ", " << position[1] << ", "
              << position[2] << "); expected finite coordinates";
          fail(path, msg.str());
        }
        mesh.vertices_mm.emplace_back(position[0], position[1], position[2]);
      }
    }
  }
  return mesh;
}

}  // namespace coxa::mesh_io
