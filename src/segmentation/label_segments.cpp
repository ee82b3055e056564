// 3D Slicer's segment keys (.seg.nrrd): Segment<i>_Name, _ID, _LabelValue, _Layer. Slicer 4.11
// and later write a 3-D volume when no segments overlap and a 4-D one (one layer per
// component) when some do; each segment is the voxels of its layer that hold its label value.
// Older Slicer wrote one layer per segment with the value 1 and no _LabelValue / _Layer keys.
#include <fmt/format.h>

#include <cctype>
#include <charconv>
#include <set>

#include "coxa/error.hpp"
#include "segmentation/label_import_detail.hpp"

namespace coxa::labelfile {

namespace {

namespace fs = std::filesystem;

std::string key_of(int index, const char* field) { return fmt::format("Segment{}_{}", index, field); }

std::int64_t whole_number(const fs::path& path, const std::string& key, const std::string& text) {
  std::int64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || text.empty())
    throw InputError(fmt::format("{}: {} is \"{}\"; expected a whole number", describe(path), key,
                                 text));
  return value;
}

}  // namespace

std::string Segment::text() const {
  return fmt::format("'{}' (label {}, layer {})", name.empty() ? id : name, value, layer);
}

std::string normalized_name(const std::string& name) {
  std::string out;
  for (const unsigned char c : name) {
    if (c == ' ' || c == '-' || c == '.' || c == '_') {
      if (!out.empty() && out.back() != '_') out += '_';
    } else {
      out += static_cast<char>(std::tolower(c));
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

std::vector<Segment> parse_segments(const fs::path& path,
                                    const std::map<std::string, std::string>& keys,
                                    int components) {
  // The segment indices present: any Segment<i>_* key counts.
  std::set<int> indices;
  for (const auto& [key, value] : keys) {
    int index = 0;
    const char* begin = key.data() + 7;  // after "Segment"
    const auto [ptr, ec] = std::from_chars(begin, key.data() + key.size(), index);
    if (ec == std::errc() && ptr != begin && *ptr == '_' && index >= 0) indices.insert(index);
  }
  std::vector<Segment> segments;
  for (const int i : indices) {
    Segment s;
    s.index = i;
    auto field = [&](const char* name) -> const std::string* {
      const auto it = keys.find(key_of(i, name));
      return it == keys.end() ? nullptr : &it->second;
    };
    if (const auto* v = field("Name")) s.name = *v;
    if (const auto* v = field("ID")) s.id = *v;
    if (const auto* v = field("LabelValue")) s.value = whole_number(path, key_of(i, "LabelValue"), *v);
    if (const auto* v = field("Layer")) {
      const std::int64_t layer = whole_number(path, key_of(i, "Layer"), *v);
      if (layer < 0 || layer >= components)
        throw InputError(fmt::format("{}: {} is {}; expected a layer in [0, {}] (the file has {} "
                                     "layer{})", describe(path), key_of(i, "Layer"), layer,
                                     components - 1, components, components == 1 ? "" : "s"));
      s.layer = static_cast<int>(layer);
    } else if (components > 1) {
      // Slicer before 4.11: one layer per segment, in segment order.
      s.layer = static_cast<int>(segments.size());
      if (s.layer >= components)
        throw InputError(fmt::format("{}: segment {} has no {} key and there are more segments "
                                     "than the file's {} layers; expected a layer for each",
                                     describe(path), i, key_of(i, "Layer"), components));
    }
    if (s.value <= 0)
      throw InputError(fmt::format("{}: {} is {}; expected a label value of at least 1 (0 is "
                                   "the background)", describe(path), key_of(i, "LabelValue"),
                                   s.value));
    segments.push_back(std::move(s));
  }
  return segments;
}

}  // namespace coxa::labelfile
