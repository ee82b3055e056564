#include "pipeline/prepare_segmentation.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "coxa/error.hpp"
#include "coxa/segmentation.hpp"

namespace coxa::pipeline {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

PreparedLabels segment_with_coxa(const CtImage& ct, const LabelImportOptions& options,
                                 const Config& config) {
  SegmentationOptions seg_options;
  seg_options.bone_threshold_hu = config.segmentation.bone_threshold_hu;
  seg_options.side = options.side;
  seg_options.threads = options.threads;
  SegmentationReport report;
  const auto t0 = std::chrono::steady_clock::now();
  PreparedLabels out;
  out.labels = segment_hip(ct.hu, seg_options, &report);
  spdlog::info("segmented: pelvis {} voxels, femur {} voxels{} ({:.2f} s)", report.pelvis_voxels,
               report.femur_voxels,
               report.split_method == "graph_cut" ? ", cut across the joint space" : "",
               seconds_since(t0));
  out.provenance.method = "coxa";
  out.provenance.split_method = report.split_method;
  out.provenance.bone_threshold_hu = seg_options.bone_threshold_hu;
  out.json.str("method", out.provenance.method)
      .str("split_method", report.split_method)
      .num("bone_threshold_hu", seg_options.bone_threshold_hu)
      .integer("femur_voxels", report.femur_voxels)
      .integer("pelvis_voxels", report.pelvis_voxels);
  return out;
}

PreparedLabels import_with(const CtImage& ct, const CtPrepareRequest& req,
                           const LabelImportOptions& options) {
  LabelImportReport report;
  const auto t0 = std::chrono::steady_clock::now();
  PreparedLabels out;
  out.labels = import_labels(req.labels, ct.hu.geometry, options, &report);
  spdlog::info("external labels ({}): femur {}, {} voxels on the CT; pelvis {}, {} voxels",
               report.format, report.femur.description, report.femur.ct_voxels,
               report.pelvis.description, report.pelvis.ct_voxels);
  spdlog::info("label grid {} x {} x {} at {:.3g} x {:.3g} x {:.3g} mm: {} ({:.2f} s)",
               report.file_dims[0], report.file_dims[1], report.file_dims[2],
               report.file_spacing_mm.x(), report.file_spacing_mm.y(), report.file_spacing_mm.z(),
               report.resampled ? "resampled to the CT's grid (nearest neighbour)"
                                : "the CT's own grid, used as is",
               seconds_since(t0));
  if (report.overlap_voxels > 0)
    spdlog::warn("{} voxels are labelled both femur and pelvis (overlapping segments); they "
                 "are kept as femur", report.overlap_voxels);
  SegmentationProvenance& p = out.provenance;
  p.method = "external_labels";
  p.label_format = report.format;
  p.label_mapping = report.mapping;
  p.femur_label = report.femur.value;
  p.pelvis_label = report.pelvis.value;
  p.femur_layer = report.femur.layer;
  p.pelvis_layer = report.pelvis.layer;
  p.femur_segment = report.femur.segment_name;
  p.pelvis_segment = report.pelvis.segment_name;
  p.resampled = report.resampled;
  out.json.str("method", p.method)
      .str("label_format", p.label_format)
      .str("label_mapping", p.label_mapping)
      .integer("femur_label", p.femur_label)
      .integer("pelvis_label", p.pelvis_label);
  if (report.file_layers > 1)
    out.json.integer("femur_layer", p.femur_layer).integer("pelvis_layer", p.pelvis_layer);
  if (!p.femur_segment.empty()) out.json.str("femur_segment", p.femur_segment);
  if (!p.pelvis_segment.empty()) out.json.str("pelvis_segment", p.pelvis_segment);
  out.json.boolean("resampled", p.resampled)
      .integer("femur_voxels", report.femur.ct_voxels)
      .integer("pelvis_voxels", report.pelvis.ct_voxels);
  out.source = "external labels (" + report.format + ")";
  return out;
}

}  // namespace

LabelImportOptions label_import_options(const CtPrepareRequest& req) {
  LabelImportOptions options;
  options.side = side_from_string(req.side);
  options.threads = req.threads;
  if (!req.label_options.empty() && req.labels.empty())
    throw ConfigError("prepare: --label chooses labels of an external segmentation; expected it "
                      "together with --labels SEG");
  for (const std::string& text : req.label_options) add_label_option(text, options);
  return options;
}

PreparedLabels segment_or_import(const CtImage& ct, const CtPrepareRequest& req,
                                 const LabelImportOptions& options, const Config& config) {
  return req.labels.empty() ? segment_with_coxa(ct, options, config)
                            : import_with(ct, req, options);
}

}  // namespace coxa::pipeline
