// Internal to the mesh readers: one parser per format plus the few helpers they share, so that
// every reader words its errors the same way ("mesh 'x.stl': ...").
#pragma once
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "coxa/error.hpp"
#include "coxa/mesh.hpp"

namespace coxa::mesh_io {

// "mesh 'path'", the prefix of every reader message.
std::string describe(const std::filesystem::path& path);

// Throws InputError("mesh 'path': " + message).
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& message);

// Throws InputError when `triangles` exceeds kMaxMeshTriangles (coxa/mesh_limits.hpp); the binary formats
// call it with their header's count, before allocating.
void check_triangle_count(const std::filesystem::path& path, std::uint64_t triangles);

// The whole file as bytes. Throws InputError if it is missing, a directory or unreadable.
std::string read_file_bytes(const std::filesystem::path& path);

// Each parser gets the file's bytes (already read) and its path for messages. They check
// indices and finiteness but not degeneracy (validate_mesh does that).
TriangleMesh parse_stl(const std::filesystem::path& path, std::string_view bytes);
TriangleMesh parse_ply(const std::filesystem::path& path, std::string_view bytes);
TriangleMesh parse_obj(const std::filesystem::path& path, std::string_view bytes);

// Parses a whole token as a number; false if any character is left over or it overflows.
// A leading '+' is accepted because std::from_chars rejects it but writers emit it.
bool parse_double(std::string_view token, double& value);
bool parse_int(std::string_view token, std::int64_t& value);

// A short printable rendering of a token for messages (long or binary garbage is cut).
std::string quote_token(std::string_view token);

inline bool all_finite(double x, double y, double z) {
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
}

// Splits text into whitespace-separated tokens while counting lines, for the ASCII formats'
// error messages ("line 17").
class TokenCursor {
 public:
  explicit TokenCursor(std::string_view text, std::size_t start = 0) : text_(text), pos_(start) {}

  // The next token, or an empty view at the end of the text.
  std::string_view next() {
    skip_space();
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(begin, pos_ - begin);
  }

  // Skips to just after the next newline (ASCII STL names and comments run to end of line).
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }

  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }

  std::size_t line() const { return line_; }

 private:
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  }
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string_view text_;
  std::size_t pos_;
  std::size_t line_ = 1;
};

}  // namespace coxa::mesh_io
