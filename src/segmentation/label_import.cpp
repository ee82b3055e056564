// import_labels (label_import.hpp): read the file, choose the femur and pelvis labels, classify
// the voxels, check the geometry against the CT, and bring the labels onto the CT's grid.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>

#include "coxa/error.hpp"
#include "coxa/label_import.hpp"
#include "segmentation/label_import_detail.hpp"

namespace coxa {

namespace labelfile {
std::string describe(const std::filesystem::path& path) {
  return "label file '" + path.string() + "'";
}
}  // namespace labelfile

namespace {

using namespace labelfile;

ImportedBone imported(const BoneLabel& b, std::int64_t file_voxels) {
  ImportedBone out;
  out.value = b.value;
  out.layer = b.layer;
  out.segment_name = b.segment_name;
  out.description = b.description;
  out.file_voxels = file_voxels;
  return out;
}

std::string mapping_text(const LabelMapping& m) {
  if (m.femur.mapping == m.pelvis.mapping) return m.femur.mapping;
  return "femur " + m.femur.mapping + ", pelvis " + m.pelvis.mapping;
}

void check_ct_grid(const VolumeGeometry& g) {
  if (g.dims[0] < 1 || g.dims[1] < 1 || g.dims[2] < 1 || g.voxel_count() > kMaxVoxels ||
      !g.spacing_mm.allFinite() || g.spacing_mm.minCoeff() <= 0 || !g.origin_mm.allFinite() ||
      !g.direction.allFinite() || std::abs(std::abs(g.direction.determinant()) - 1.0) > 1e-3)
    throw InputError(fmt::format("the CT's grid ({} x {} x {} voxels) is not a valid volume; "
                                 "expected positive dimensions and spacing and an orthonormal "
                                 "direction", g.dims[0], g.dims[1], g.dims[2]));
}

}  // namespace

LabelVolume import_labels(const std::filesystem::path& file, const VolumeGeometry& ct_grid,
                          const LabelImportOptions& options, LabelImportReport* report) {
  check_ct_grid(ct_grid);
  LabelMapping mapping;
  Classified classified;
  LabelImportReport r;
  std::vector<Segment> segments;
  {
    RawLabelFile raw = read_label_file(file);
    segments = parse_segments(file, raw.segment_keys, raw.components);
    mapping = choose_labels(file, segments, raw.components, options);
    classified = classify(file, raw, mapping);
    r.format = raw.format == "nrrd" && !segments.empty() ? "slicer-seg-nrrd" : raw.format;
    r.file_layers = raw.components;
  }  // the stored voxels are freed here, before the CT-grid volume is allocated
  require_bones_present(file, mapping, classified, segments);
  check_against_ct(file, classified, mapping, ct_grid);

  const VolumeGeometry& g = classified.labels.geometry;
  r.file_dims = g.dims;
  r.file_spacing_mm = g.spacing_mm;
  r.mapping = mapping_text(mapping);
  r.femur = imported(mapping.femur, classified.femur_voxels);
  r.pelvis = imported(mapping.pelvis, classified.pelvis_voxels);
  r.overlap_voxels = classified.overlap_voxels;
  LabelVolume labels;
  if (same_grid(g, ct_grid)) {
    labels = std::move(classified.labels);
    labels.geometry = ct_grid;  // equal within 1 % of a voxel: the CT's is the reference
  } else {
    r.resampled = true;
    labels = resample_nearest(classified.labels, ct_grid, options.threads);
  }
  for (const std::uint8_t l : labels.data) {
    r.femur.ct_voxels += l == label_femur;
    r.pelvis.ct_voxels += l == label_pelvis;
  }
  // The geometry check keeps most of each bone inside the CT, but a label grid far finer than
  // the CT's could still fall between its voxel centres.
  for (const auto* bone : {&r.femur, &r.pelvis})
    if (bone->ct_voxels == 0)
      throw InputError(fmt::format("{}: {} ({} voxels in the file) covers no voxel centre of the "
                                   "CT after resampling; expected a bone the CT's grid resolves",
                                   describe(file), bone->description, bone->file_voxels));
  if (r.resampled && g.spacing_mm.maxCoeff() > 2.0 * ct_grid.spacing_mm.maxCoeff())
    spdlog::warn("{}: its voxels ({:.3g} x {:.3g} x {:.3g} mm) are more than twice as coarse as "
                 "the CT's; the bone edges come from the CT, but the labels only say where to "
                 "look within a voxel of that size", describe(file), g.spacing_mm.x(),
                 g.spacing_mm.y(), g.spacing_mm.z());
  if (report) *report = r;
  return labels;
}

}  // namespace coxa
