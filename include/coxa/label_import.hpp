// External segmentations (`coxa prepare CT --labels SEG`): a label volume made elsewhere
// (TotalSegmentator, 3D Slicer, ...) read and turned into coxa's LabelVolume (0 background,
// 1 pelvis, 2 femur) on the CT's voxel grid, in place of coxa's own segmentation.
//
// Formats: NIfTI-1 (.nii, .nii.gz), NRRD (.nrrd, .nhdr) including 3D Slicer's .seg.nrrd (a
// 3-D volume, or a 4-D one with one layer per component where segments overlap), MetaImage
// (.mha, .mhd). Which labels mean femur and pelvis: docs/external-labels.md. The reading is
// done with ITK (docs/dependencies.md), which only src/segmentation sees.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "coxa/model_types.hpp"
#include "coxa/volume.hpp"

namespace coxa {

// One bone's label in the file: a label number (`value`), or a segment name for files that
// carry names (Slicer's .seg.nrrd), matched as docs/external-labels.md says.
struct LabelChoice {
  std::optional<std::int64_t> value;
  std::string name;  // used when value is empty
  std::string text() const { return value ? std::to_string(*value) : name; }
};

struct LabelImportOptions {
  Side side = Side::right;               // picks femur_<side> and hip_<side>
  std::optional<LabelChoice> femur, pelvis;  // overrides of the default mapping (--label)
  int threads = 0;                       // 0 = all cores
};

// Adds one `--label BONE=VALUE` (BONE femur | pelvis, VALUE a whole number >= 1 or a segment
// name) to `options`. Throws ConfigError (exit 2) naming the text and what was expected when
// it is malformed, names another bone, or gives a bone a second time.
void add_label_option(const std::string& text, LabelImportOptions& options);

// What the import chose and did, for the log, model.h5 and --json. It holds no path and no
// field of the file's header other than the chosen label numbers and the names they were
// chosen by. (`description`, with whatever the file calls the segment, is for the log only.)
struct ImportedBone {
  std::int64_t value = 0;    // the label number in the file
  int layer = 0;             // the component (Slicer layer) it lies in; 0 for a 3-D file
  // The segment's name when it was chosen by name (TotalSegmentator's, or the one given with
  // --label), else "": a segment chosen by its number may carry any text, kept out of outputs.
  std::string segment_name;
  std::string description;   // e.g. "label 76 (femur_right, TotalSegmentator v2)"
  std::int64_t file_voxels = 0;  // voxels with this label in the file
  std::int64_t ct_voxels = 0;    // voxels labelled on the CT's grid after resampling
};

struct LabelImportReport {
  std::string format;   // "nifti" | "nrrd" | "slicer-seg-nrrd" | "metaimage"
  std::string mapping;  // "totalsegmentator-v2-numbers" | "segment-names" | "command-line" | mixed
  ImportedBone femur, pelvis;
  std::array<std::int64_t, 3> file_dims{0, 0, 0};
  int file_layers = 1;
  Eigen::Vector3d file_spacing_mm{0, 0, 0};
  bool resampled = false;  // false: the file was already on the CT's grid, used as is
  std::int64_t overlap_voxels = 0;  // voxels both femur and pelvis (layered files); femur kept
};

// Reads `file` and returns its femur and pelvis of options.side on `ct_grid`. A file on the
// CT's grid is used as is; one on any other grid (spacing, origin, direction, extent) is
// resampled by nearest neighbour (the CT voxel's centre, in the file's continuous index,
// rounded to the nearest voxel). Throws InputError (exit 3) naming the file, the quantity,
// its value and what was expected when: the file is unreadable or of an unsupported format,
// type or dimension; it exceeds the size limits (checked before anything is allocated); a
// voxel value is not a whole number; the labels looked for are absent or hold no voxel (the
// message lists what was looked for and which labels the file holds); the label volume does
// not overlap the CT, or less than half of the labelled femur or pelvis lies inside the CT's
// field of view (docs/external-labels.md, "Geometry").
LabelVolume import_labels(const std::filesystem::path& file, const VolumeGeometry& ct_grid,
                          const LabelImportOptions& options, LabelImportReport* report = nullptr);

}  // namespace coxa
