// A joint model from a phantom CT through the real CT path (segment, prepare), written to a
// model.h5 with its label volume as `coxa prepare` writes it: the fixture of the tests that
// sweep or report on a CT model.
#pragma once
#include <filesystem>

#include "coxa/ct_prepare.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/phantom.hpp"
#include "coxa/segmentation.hpp"

namespace coxa::test {

struct PhantomModel {
  JointModel model;
  LabelVolume labels;
};

inline PhantomModel phantom_model(const PhantomSpec& spec, const std::filesystem::path& model_file) {
  const HuVolume ct = make_phantom(spec);
  SegmentationOptions so;
  so.side = spec.side;
  PhantomModel p;
  p.labels = segment_hip(ct, so);
  p.model = prepare_from_ct(ct, p.labels, spec.side, JointSurfaceConfig{});
  h5::File f = h5::File::create(model_file);
  write_provenance(f, FileProvenance{"", "cpu", "cpu", "prepare"});
  write_model(f, p.model);
  write_labels(f, p.labels);
  return p;
}

}  // namespace coxa::test
