// Internal to import_labels (label_import.hpp): the stages from a label file to the CT's grid,
// one file each: reading through ITK (label_file_itk.cpp, the only file that sees ITK's
// headers), Slicer's segment keys (label_segments.cpp), the choice of the femur and pelvis
// labels (label_mapping.cpp), the file's voxels to 0/1/2 (label_classify.cpp), and the
// geometry check and resampling (label_resample.cpp).
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "coxa/label_import.hpp"
#include "coxa/volume.hpp"
#include "imaging/image_limits.hpp"

namespace coxa::labelfile {

// "label file 'path'", the prefix of every message about the file.
std::string describe(const std::filesystem::path& path);

// Limits checked from the header, before anything is allocated. The voxel bound is the CT
// readers' (imaging/image_limits.hpp): a label file covers the CT's grid; 64 layers is far
// beyond what Slicer writes for a few overlapping bones.
using ::coxa::imaging::kMaxVoxels;
constexpr int kMaxLayers = 64;
constexpr std::int64_t kMaxBytes = std::int64_t{1} << 32;  // 4 GiB of stored voxels

enum class ComponentType { u8, i8, u16, i16, u32, i32, u64, i64, f32, f64 };
std::size_t bytes_of(ComponentType type);
const char* name_of(ComponentType type);

// A label file as stored: geometry in LPS, the voxels' bytes (the components, i.e. Slicer's
// layers, interleaved fastest, then i, j, k), and only those header keys the mapping reads
// (Slicer's Segment<i>_Name / _ID / _LabelValue / _Layer) — no other header field is kept.
struct RawLabelFile {
  std::string format;  // "nifti" | "nrrd" | "metaimage"
  VolumeGeometry geometry;
  int components = 1;
  ComponentType type = ComponentType::u8;
  std::vector<unsigned char> bytes;
  std::map<std::string, std::string> segment_keys;
};

// label_file_itk.cpp. InputError for a missing file, an extension other than the supported
// ones, an unreadable or truncated file, a volume that is not 3-D, a component type that is
// not an integer or float, the limits above, non-positive spacing or a sheared grid.
RawLabelFile read_label_file(const std::filesystem::path& path);

// One segment of a Slicer segmentation (Segment<index>_* keys).
struct Segment {
  int index = 0;
  std::string name, id;
  int layer = 0;
  std::int64_t value = 1;
  std::string text() const;  // "'femur_left' (label 1, layer 0)"
};

// label_segments.cpp. The segments described by `keys` (empty when there are none). Missing
// _LabelValue / _Layer keys take what Slicer before 4.11 meant: value 1, one layer per segment
// in a 4-D file. InputError naming the key for a value that is not a whole number or a layer
// outside [0, components).
std::vector<Segment> parse_segments(const std::filesystem::path& path,
                                    const std::map<std::string, std::string>& keys,
                                    int components);
// Lower case, runs of ' ', '-', '.', '_' turned into one '_', trimmed: "Left Femur" ->
// "left_femur".
std::string normalized_name(const std::string& name);

// The label chosen for one bone: which layer, which value, and how it was chosen.
struct BoneLabel {
  int layer = 0;
  std::int64_t value = 0;
  std::string segment_name;  // "" without names, or when chosen by number (label_mapping.cpp)
  std::string description;   // for messages and the model file
  std::string mapping;       // "totalsegmentator-v2-numbers" | "segment-names" | "command-line"
};
struct LabelMapping {
  BoneLabel femur, pelvis;
  Side side = Side::right;
};

// TotalSegmentator's class numbers for the hip bones (map_to_binary.py, task "total").
struct TotalSegmentatorHip {
  std::int64_t femur_left, femur_right, hip_left, hip_right;
};
inline constexpr TotalSegmentatorHip k_totalseg_v2{75, 76, 77, 78};
inline constexpr TotalSegmentatorHip k_totalseg_v1{88, 89, 90, 91};

// label_mapping.cpp. The femur and pelvis labels of options.side: the --label overrides, else
// the segments named femur_<side> / hip_<side>, else TotalSegmentator v2's numbers. InputError
// (exit 3) when a named segment is absent (listing the file's segments), a number is
// ambiguous across layers, or both bones resolve to the same label.
LabelMapping choose_labels(const std::filesystem::path& path, const std::vector<Segment>& segments,
                           int components, const LabelImportOptions& options);

// The file's voxels classified on the file's own grid, with an inventory of what it holds.
struct Classified {
  LabelVolume labels;  // 0 / 1 pelvis / 2 femur, geometry of the file
  std::int64_t femur_voxels = 0, pelvis_voxels = 0;
  std::int64_t overlap_voxels = 0;  // in both (layered files); kept as femur
  // Per layer: label value -> voxel count (0 left out).
  std::vector<std::map<std::int64_t, std::int64_t>> values;
};

// label_classify.cpp. InputError naming the value for a voxel that is not a whole number, and
// for a layer with more distinct values than a label volume has (an intensity image: a CT's
// thousands of HU values; TotalSegmentator's largest task has 117 classes).
inline constexpr std::size_t k_max_distinct_labels = 1000;
Classified classify(const std::filesystem::path& path, const RawLabelFile& raw,
                    const LabelMapping& mapping);

// label_mapping.cpp. InputError (exit 3) unless the femur and the pelvis both hold voxels; the
// message says which labels were looked for and lists those the file holds.
void require_bones_present(const std::filesystem::path& path, const LabelMapping& mapping,
                           const Classified& classified, const std::vector<Segment>& segments);

// label_resample.cpp. True when every voxel centre of `a` lies within 1 % of a voxel of the
// same voxel's centre in `b` (same dims; float-stored affines differ by far less).
bool same_grid(const VolumeGeometry& a, const VolumeGeometry& b);
// InputError unless the file's labels agree with the CT's geometry (docs/external-labels.md):
// the two volumes overlap, and at least half of the femur's and of the pelvis's labelled
// voxels lie inside the CT's field of view.
void check_against_ct(const std::filesystem::path& path, const Classified& classified,
                      const LabelMapping& mapping, const VolumeGeometry& ct);
inline constexpr double k_min_inside_fraction = 0.5;
// Nearest-neighbour resampling of `labels` onto `target` (0 outside the source).
LabelVolume resample_nearest(const LabelVolume& labels, const VolumeGeometry& target, int threads);


}  // namespace coxa::labelfile
