// The segmentation step of `coxa prepare CT`: coxa's own (segment_hip), or an external label
// file's (--labels SEG, import_labels), with what the model file and --json record about it.
#pragma once
#include "io/json_writer.hpp"
#include "pipeline/prepare_ct.hpp"
#include "coxa/ct_io.hpp"
#include "coxa/label_import.hpp"
#include "io/model_file.hpp"

namespace coxa::pipeline {

struct PreparedLabels {
  LabelVolume labels;
  SegmentationProvenance provenance;
  JsonObject json;     // the --json summary's "segmentation" object
  std::string source;  // for the model's source description, e.g. "external labels (nifti)"
};

// The --label options of `request` (and that they come with --labels); ConfigError (exit 2)
// when malformed. Called before any file is read.
LabelImportOptions label_import_options(const CtPrepareRequest& request);

PreparedLabels segment_or_import(const CtImage& ct, const CtPrepareRequest& request,
                                 const LabelImportOptions& label_options, const Config& config);

}  // namespace coxa::pipeline
