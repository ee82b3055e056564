// Which labels of an external segmentation are the femur and the pelvis of the analysed side
// (docs/external-labels.md, "Label mapping"): the --label overrides first; else, in a file
// that names its segments (Slicer's .seg.nrrd), the segments TotalSegmentator calls
// femur_<side> and hip_<side>; else TotalSegmentator v2's class numbers (task "total").
#include <fmt/format.h>

#include "coxa/error.hpp"
#include "segmentation/label_import_detail.hpp"

namespace coxa::labelfile {

namespace {

namespace fs = std::filesystem;

const char* side_word(Side side) { return side == Side::left ? "left" : "right"; }

// TotalSegmentator's own segment name (femur_right) in either word order, as its Slicer
// extension writes it: the class name as the segment ID, "Right femur"-like standard names.
bool matches_default(const Segment& s, const std::string& bone_word, const std::string& side) {
  for (const std::string* text : {&s.name, &s.id}) {
    const std::string n = normalized_name(*text);
    if (n == bone_word + "_" + side || n == side + "_" + bone_word) return true;
  }
  return false;
}

bool matches_exact(const Segment& s, const std::string& wanted) {
  const std::string w = normalized_name(wanted);
  return normalized_name(s.name) == w || (!s.id.empty() && normalized_name(s.id) == w);
}

std::string list_segments(const std::vector<Segment>& segments) {
  std::string out;
  const std::size_t shown = std::min<std::size_t>(segments.size(), 24);
  for (std::size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + segments[i].text();
  if (segments.size() > shown) out += fmt::format(" and {} more", segments.size() - shown);
  return out;
}

// `keep_name`: whether the segment's name may be recorded in the outputs. Only a name that is
// TotalSegmentator's anatomy name or the one typed with --label is: a segment chosen by its
// number could be named anything, and no free text of an input file reaches an output.
BoneLabel from_segment(const Segment& s, const std::string& mapping, const std::string& how,
                       bool keep_name) {
  BoneLabel b;
  b.layer = s.layer;
  b.value = s.value;
  if (keep_name) b.segment_name = s.name.empty() ? s.id : s.name;
  b.description = "segment " + s.text() + how;
  b.mapping = mapping;
  return b;
}

std::vector<const Segment*> find(const std::vector<Segment>& segments, auto&& predicate) {
  std::vector<const Segment*> out;
  for (const Segment& s : segments)
    if (predicate(s)) out.push_back(&s);
  return out;
}

[[noreturn]] void ambiguous(const fs::path& path, const std::string& what,
                            const std::vector<const Segment*>& matches) {
  std::string list;
  for (std::size_t i = 0; i < matches.size(); ++i) list += (i ? ", " : "") + matches[i]->text();
  throw InputError(fmt::format("{}: {} matches {} segments: {}; expected exactly one (name the "
                               "segment with --label BONE=NAME)",
                               describe(path), what, matches.size(), list));
}

struct Wanted {
  const char* bone;          // "femur" | "pelvis"
  std::string ts_word;       // TotalSegmentator's word: "femur" | "hip"
  std::int64_t ts_value;     // TotalSegmentator v2's number for this side
};

BoneLabel choose_one(const fs::path& path, const std::vector<Segment>& segments, int components,
                     const std::optional<LabelChoice>& choice, const Wanted& w, Side side) {
  const std::string option = choice ? fmt::format("--label {}={}", w.bone, choice->text()) : "";
  const std::string ts_name = w.ts_word + "_" + side_word(side);
  if (choice && choice->value) {
    const std::int64_t v = *choice->value;
    const auto matches = find(segments, [&](const Segment& s) { return s.value == v; });
    if (matches.size() == 1)
      return from_segment(*matches[0], "command-line", " (" + option + ")", false);
    if (matches.size() > 1) ambiguous(path, option, matches);
    if (components > 1)
      throw InputError(fmt::format("{}: {}: no segment has label {}; the file's segments are: "
                                   "{}; expected the label of one of them",
                                   describe(path), option, v, list_segments(segments)));
    BoneLabel b;
    b.value = v;
    b.description = fmt::format("label {} ({})", v, option);
    b.mapping = "command-line";
    return b;
  }
  if (choice) {
    if (segments.empty())
      throw InputError(fmt::format("{}: {} names a segment, but the file carries no segment "
                                   "names (a plain label volume); expected a label number, e.g. "
                                   "--label {}={} (TotalSegmentator v2's {})",
                                   describe(path), option, w.bone, w.ts_value, ts_name));
    const auto matches =
        find(segments, [&](const Segment& s) { return matches_exact(s, choice->name); });
    if (matches.size() == 1)
      return from_segment(*matches[0], "command-line", " (" + option + ")", true);
    if (matches.size() > 1) ambiguous(path, option, matches);
    throw InputError(fmt::format("{}: {}: no segment has that name or ID; the file's segments "
                                 "are: {}", describe(path), option, list_segments(segments)));
  }
  if (!segments.empty()) {
    const auto matches = find(segments, [&](const Segment& s) {
      return matches_default(s, w.ts_word, side_word(side));
    });
    if (matches.size() == 1) return from_segment(*matches[0], "segment-names", "", true);
    if (matches.size() > 1) ambiguous(path, std::string("the ") + w.bone + " name " + ts_name, matches);
    throw InputError(fmt::format(
        "{}: no segment is named {} (or '{} {}'), the {} of the {} hip; the file's segments are: "
        "{}; expected TotalSegmentator's segment names (femur_left, femur_right, hip_left, "
        "hip_right) or the {}'s segment given with --label {}=NAME",
        describe(path), ts_name, side_word(side), w.ts_word, w.bone, side_word(side),
        list_segments(segments), w.bone, w.bone));
  }
  BoneLabel b;
  b.value = w.ts_value;
  b.description = fmt::format("label {} ({} in TotalSegmentator v2's numbering)", w.ts_value, ts_name);
  b.mapping = "totalsegmentator-v2-numbers";
  return b;
}

std::string present_labels(const Classified& c, const std::vector<Segment>& segments) {
  std::string out;
  std::size_t shown = 0, total = 0;
  for (std::size_t layer = 0; layer < c.values.size(); ++layer) {
    if (c.values.size() > 1) out += fmt::format("{}layer {}: ", layer ? "; " : "", layer);
    if (c.values[layer].empty()) out += "none";
    bool first = true;
    for (const auto& [value, count] : c.values[layer]) {
      ++total;
      if (shown >= 24) continue;
      ++shown;
      std::string name;
      for (const Segment& s : segments)
        if (s.layer == static_cast<int>(layer) && s.value == value)
          name = " '" + (s.name.empty() ? s.id : s.name) + "'";
      out += fmt::format("{}{}{} ({} voxels)", first ? "" : ", ", value, name, count);
      first = false;
    }
  }
  if (total > shown) out += fmt::format(" and {} more", total - shown);
  return total == 0 ? std::string("no labelled voxel at all") : "labels " + out;
}

bool holds(const Classified& c, std::int64_t value) {
  return !c.values.empty() && c.values[0].count(value) > 0;
}

// Hints for plain files read with TotalSegmentator v2's numbers: a v1 file, or the other side.
std::string numbering_hints(const Classified& c, const LabelMapping& m, Side side) {
  if (m.femur.mapping != "totalsegmentator-v2-numbers" &&
      m.pelvis.mapping != "totalsegmentator-v2-numbers")
    return "";
  std::string hints;
  const auto& v1 = k_totalseg_v1;
  const bool left = side == Side::left;
  if (holds(c, v1.femur_left) || holds(c, v1.femur_right) || holds(c, v1.hip_left) ||
      holds(c, v1.hip_right))
    hints += fmt::format(
        "; labels of TotalSegmentator v1's hip bones are present (v1 numbered femur_left {}, "
        "femur_right {}, hip_left {}, hip_right {}): for a v1 file give --label femur={} --label "
        "pelvis={}",
        v1.femur_left, v1.femur_right, v1.hip_left, v1.hip_right,
        left ? v1.femur_left : v1.femur_right, left ? v1.hip_left : v1.hip_right);
  const auto& v2 = k_totalseg_v2;
  if (holds(c, left ? v2.femur_right : v2.femur_left) || holds(c, left ? v2.hip_right : v2.hip_left))
    hints += fmt::format("; the {} hip's bones are present: is --side {} meant?",
                         left ? "right" : "left", left ? "right" : "left");
  return hints;
}

}  // namespace

LabelMapping choose_labels(const fs::path& path, const std::vector<Segment>& segments,
                           int components, const LabelImportOptions& options) {
  if (components > 1 && segments.empty())
    throw InputError(fmt::format("{}: each voxel has {} components but the file has no 3D Slicer "
                                 "segment keys (Segment<i>_Layer) saying which is which; "
                                 "expected a 3-D label volume or a Slicer .seg.nrrd",
                                 describe(path), components));
  const bool left = options.side == Side::left;
  const auto& v2 = k_totalseg_v2;
  LabelMapping m;
  m.side = options.side;
  m.femur = choose_one(path, segments, components, options.femur,
                       Wanted{"femur", "femur", left ? v2.femur_left : v2.femur_right},
                       options.side);
  m.pelvis = choose_one(path, segments, components, options.pelvis,
                        Wanted{"pelvis", "hip", left ? v2.hip_left : v2.hip_right}, options.side);
  if (m.femur.layer == m.pelvis.layer && m.femur.value == m.pelvis.value)
    throw InputError(fmt::format("{}: the femur ({}) and the pelvis ({}) are the same label; "
                                 "expected two different labels",
                                 describe(path), m.femur.description, m.pelvis.description));
  return m;
}

void require_bones_present(const fs::path& path, const LabelMapping& m, const Classified& c,
                           const std::vector<Segment>& segments) {
  std::vector<std::string> missing;
  if (c.femur_voxels == 0) missing.push_back("the femur, " + m.femur.description);
  if (c.pelvis_voxels == 0) missing.push_back("the pelvis, " + m.pelvis.description);
  if (missing.empty()) return;
  throw InputError(fmt::format(
      "{}: no voxel holds {}; the file holds {}{}; expected both bones of the analysed hip (give "
      "their labels with --label femur=N --label pelvis=M)",
      describe(path), missing.size() == 2 ? missing[0] + " nor " + missing[1] : missing[0],
      present_labels(c, segments), numbering_hints(c, m, m.side)));
}

}  // namespace coxa::labelfile
