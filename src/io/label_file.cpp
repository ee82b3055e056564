// /model/labels: the segmentation in model.h5, compressed (label volumes are mostly zeros and
// long runs, so deflate shrinks them ~50x).
#include <fmt/format.h>

#include "coxa/error.hpp"
#include "io/model_file.hpp"

namespace coxa {

void write_labels(h5::File& file, const LabelVolume& labels) {
  const VolumeGeometry& g = labels.geometry;
  const auto nx = static_cast<h5::hsize>(g.dims[0]), ny = static_cast<h5::hsize>(g.dims[1]),
             nz = static_cast<h5::hsize>(g.dims[2]);
  // HDF5 dims are slowest-first: (nz, ny, nx) matches data[i + nx (j + ny k)].
  h5::Storage storage;
  storage.chunk = {std::min<h5::hsize>(nz, 16), std::min<h5::hsize>(ny, 64),
                   std::min<h5::hsize>(nx, 64)};
  storage.deflate_level = 4;
  file.write("/model/labels/voxels", labels.data, {nz, ny, nx}, "", storage);
  file.set_attr("/model/labels/voxels", "names", std::string("0:background,1:pelvis,2:femur"));
  file.set_attr("/model/labels/voxels", "axes", std::string("k,j,i (slice, row, column)"));
  file.write("/model/labels/spacing_mm", std::vector<double>{g.spacing_mm.x(), g.spacing_mm.y(), g.spacing_mm.z()},
             {3}, "mm");
  file.write("/model/labels/origin_mm", std::vector<double>{g.origin_mm.x(), g.origin_mm.y(), g.origin_mm.z()}, {3},
             "mm");
  std::vector<double> dir(9);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) dir[static_cast<std::size_t>(3 * r + c)] = g.direction(r, c);
  file.write("/model/labels/direction", dir, {3, 3}, "1");
}

void write_segmentation_provenance(h5::File& file, const SegmentationProvenance& p) {
  const std::string g = "/model/labels";
  file.set_attr(g, "segmentation_method", p.method);
  if (p.method != "external_labels") {
    file.set_attr(g, "bone_threshold_hu", p.bone_threshold_hu);
    if (!p.split_method.empty()) file.set_attr(g, "split_method", p.split_method);
    return;
  }
  file.set_attr(g, "label_file_format", p.label_format);
  file.set_attr(g, "label_mapping", p.label_mapping);
  file.set_attr(g, "femur_label", p.femur_label);
  file.set_attr(g, "pelvis_label", p.pelvis_label);
  file.set_attr(g, "femur_layer", p.femur_layer);
  file.set_attr(g, "pelvis_layer", p.pelvis_layer);
  if (!p.femur_segment.empty()) file.set_attr(g, "femur_segment", p.femur_segment);
  if (!p.pelvis_segment.empty()) file.set_attr(g, "pelvis_segment", p.pelvis_segment);
  file.set_attr(g, "resampled_to_ct", std::int64_t{p.resampled ? 1 : 0});
}

LabelVolume read_labels(const h5::File& file) {
  if (!file.exists("/model/labels/voxels"))
    throw InputError(fmt::format("model file '{}' has no /model/labels (a model prepared from "
                                 "meshes carries no bones); expected a model prepared from a CT",
                                 file.path().string()));
  LabelVolume labels;
  h5::Array<std::uint8_t> vox = file.read_u8("/model/labels/voxels");
  if (vox.dims.size() != 3)
    throw InputError(fmt::format("model file '{}': /model/labels/voxels has rank {}; expected 3",
                                 file.path().string(), vox.dims.size()));
  labels.geometry.dims = {static_cast<std::int64_t>(vox.dims[2]),
                          static_cast<std::int64_t>(vox.dims[1]),
                          static_cast<std::int64_t>(vox.dims[0])};
  labels.data = std::move(vox.data);
  const auto sp = file.read_f64("/model/labels/spacing_mm").data;
  const auto og = file.read_f64("/model/labels/origin_mm").data;
  const auto dr = file.read_f64("/model/labels/direction").data;
  if (sp.size() != 3 || og.size() != 3 || dr.size() != 9)
    throw InputError(fmt::format("model file '{}': label geometry has the wrong shape",
                                 file.path().string()));
  labels.geometry.spacing_mm = Eigen::Vector3d(sp[0], sp[1], sp[2]);
  labels.geometry.origin_mm = Eigen::Vector3d(og[0], og[1], og[2]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) labels.geometry.direction(r, c) = dr[static_cast<std::size_t>(3 * r + c)];
  return labels;
}

}  // namespace coxa
