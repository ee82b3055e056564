// External segmentations (`coxa prepare CT --labels SEG`): the phantom's ground-truth labels
// relabelled to TotalSegmentator's numbers and names, written as NIfTI, NRRD, Slicer .seg.nrrd
// (3-D and 4-D layered) and MetaImage, on the CT's grid and on other grids; the label mapping
// and its overrides; the refusals (exit 3 and nothing written; exit 2 for a malformed --label).
//
// The label files are written without ITK: NIfTI and MetaImage with coxa's own CT writers
// (int16 voxels), NRRD by hand below, so the reader is checked against independent writers.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <numbers>

#include "coxa/ct_io.hpp"
#include "coxa/ct_prepare.hpp"
#include "coxa/error.hpp"
#include "io/hdf5_file.hpp"
#include "coxa/label_import.hpp"
#include "io/model_file.hpp"
#include "coxa/phantom.hpp"
#include "test_support.hpp"

namespace coxa {
namespace {

namespace fs = std::filesystem;

// TotalSegmentator v2 ("total" task): femur_left 75, femur_right 76, hip_left 77, hip_right 78.
constexpr int ts_femur_left = 75, ts_femur_right = 76, ts_hip_left = 77, ts_hip_right = 78;
constexpr int ts_sacrum = 25;

PhantomSpec small_spec(Side side = Side::right) {
  PhantomSpec s;
  s.side = side;
  s.lce_deg = 25.0;
  return s;  // 160 x 160 x 140 voxels of 0.75 mm
}

struct Phantom {
  PhantomSpec spec;
  HuVolume ct;
  LabelVolume truth;  // 1 pelvis, 2 femur on the CT's grid
  PhantomTruth anatomy;
};

Phantom make(Side side = Side::right) {
  Phantom p;
  p.spec = small_spec(side);
  p.ct = make_phantom(p.spec, &p.anatomy);
  p.truth = make_phantom_labels(p.spec);
  return p;
}

// A volume of label numbers (int16, as coxa's NIfTI / MetaImage writers store them) with the
// phantom's pelvis and femur as `pelvis_value` / `femur_value`, plus a decoy block of
// `decoy_value` (e.g. TotalSegmentator's sacrum) in a corner that holds no bone.
HuVolume relabelled(const LabelVolume& truth, int pelvis_value, int femur_value,
                    int decoy_value = ts_sacrum) {
  HuVolume v;
  v.geometry = truth.geometry;
  v.data.resize(truth.data.size());
  for (std::size_t n = 0; n < truth.data.size(); ++n)
    v.data[n] = static_cast<std::int16_t>(truth.data[n] == label_pelvis  ? pelvis_value
                                          : truth.data[n] == label_femur ? femur_value
                                                                         : 0);
  if (decoy_value > 0)
    for (std::int64_t k = 0; k < 6; ++k)
      for (std::int64_t j = 0; j < 6; ++j)
        for (std::int64_t i = 0; i < 6; ++i) {
          EXPECT_EQ(truth.at(i, j, k), label_background) << "the decoy block covers bone";
          v.at(i, j, k) = static_cast<std::int16_t>(decoy_value);
        }
  return v;
}

// Nearest-neighbour sampling of `truth` at the centres of `grid` (the test's own, written
// independently of the importer's).
LabelVolume on_grid(const LabelVolume& truth, const VolumeGeometry& grid) {
  LabelVolume out;
  out.geometry = grid;
  out.data.assign(static_cast<std::size_t>(grid.voxel_count()), 0);
  for (std::int64_t k = 0; k < grid.dims[2]; ++k)
    for (std::int64_t j = 0; j < grid.dims[1]; ++j)
      for (std::int64_t i = 0; i < grid.dims[0]; ++i) {
        const Eigen::Vector3d x = truth.geometry.to_index(grid.to_lps(Eigen::Vector3d(i, j, k)));
        const Eigen::Vector3d r = x.array().round();
        const auto a = static_cast<std::int64_t>(r.x()), b = static_cast<std::int64_t>(r.y()),
                   c = static_cast<std::int64_t>(r.z());
        if (truth.geometry.inside(a, b, c)) out.at(i, j, k) = truth.at(a, b, c);
      }
  return out;
}

// ---- a small NRRD writer (raw little-endian), Slicer's segment keys included ----

struct NrrdSegment {
  std::string id, name;
  int layer = -1, value = -1;  // -1: the key is left out (Slicer before 4.11)
};

struct NrrdFile {
  VolumeGeometry geometry;
  int layers = 1;      // > 1: a 4-D file with a "list" axis first
  std::string type = "uint8";  // "uint8" | "int16" | "float"
  std::vector<double> values;  // layers * voxels, layer fastest
  std::vector<NrrdSegment> segments;
  std::vector<std::string> extra_lines;  // further header lines, as written
  bool detached = false;  // .nhdr + .raw
};

std::string number(double v) { return fmt::format("{:.17g}", v); }

void write_nrrd(const NrrdFile& f, const fs::path& path) {
  const VolumeGeometry& g = f.geometry;
  std::string h = "NRRD0004\n";
  h += "type: " + f.type + "\n";
  h += fmt::format("dimension: {}\n", f.layers > 1 ? 4 : 3);
  h += "space: left-posterior-superior\n";
  h += f.layers > 1 ? fmt::format("sizes: {} {} {} {}\n", f.layers, g.dims[0], g.dims[1], g.dims[2])
                    : fmt::format("sizes: {} {} {}\n", g.dims[0], g.dims[1], g.dims[2]);
  h += "space directions:";
  if (f.layers > 1) h += " none";
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d axis = g.direction.col(a) * g.spacing_mm[a];
    h += " (" + number(axis.x()) + "," + number(axis.y()) + "," + number(axis.z()) + ")";
  }
  h += "\n";
  h += f.layers > 1 ? "kinds: list domain domain domain\n" : "kinds: domain domain domain\n";
  h += "endian: little\nencoding: raw\n";
  h += "space origin: (" + number(g.origin_mm.x()) + "," + number(g.origin_mm.y()) + "," +
       number(g.origin_mm.z()) + ")\n";
  for (std::size_t s = 0; s < f.segments.size(); ++s) {
    const NrrdSegment& seg = f.segments[s];
    if (!seg.id.empty()) h += fmt::format("Segment{}_ID:={}\n", s, seg.id);
    if (!seg.name.empty()) h += fmt::format("Segment{}_Name:={}\n", s, seg.name);
    if (seg.value >= 0) h += fmt::format("Segment{}_LabelValue:={}\n", s, seg.value);
    if (seg.layer >= 0) h += fmt::format("Segment{}_Layer:={}\n", s, seg.layer);
  }
  for (const auto& line : f.extra_lines) h += line + "\n";
  std::string data;
  for (const double v : f.values) {
    if (f.type == "uint8") {
      data += static_cast<char>(static_cast<std::uint8_t>(v));
    } else if (f.type == "int16") {
      const auto s = static_cast<std::int16_t>(v);
      data.append(reinterpret_cast<const char*>(&s), 2);
    } else {
      const auto x = static_cast<float>(v);
      data.append(reinterpret_cast<const char*>(&x), 4);
    }
  }
  if (f.detached) {
    const fs::path raw = fs::path(path).replace_extension(".raw");
    h += "data file: " + raw.filename().string() + "\n";
    std::ofstream(path, std::ios::binary) << h;
    std::ofstream(raw, std::ios::binary) << data;
  } else {
    std::ofstream(path, std::ios::binary) << h << "\n" << data;
  }
}

// One layer of label numbers from the phantom's labels.
std::vector<double> layer_values(const LabelVolume& labels, int pelvis_value, int femur_value) {
  std::vector<double> v(labels.data.size());
  for (std::size_t n = 0; n < v.size(); ++n)
    v[n] = labels.data[n] == label_pelvis ? pelvis_value
           : labels.data[n] == label_femur ? femur_value
                                           : 0;
  return v;
}

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::int64_t count(const LabelVolume& v, std::uint8_t label) {
  return std::count(v.data.begin(), v.data.end(), label);
}

// Voxels where two label volumes on the same grid differ.
std::int64_t differing(const LabelVolume& a, const LabelVolume& b) {
  EXPECT_EQ(a.data.size(), b.data.size());
  std::int64_t n = 0;
  for (std::size_t i = 0; i < std::min(a.data.size(), b.data.size()); ++i) n += a.data[i] != b.data[i];
  return n;
}

struct CliRun {
  fs::path dir, ct, model, log, json;
};

// Writes the phantom's CT as NIfTI into a fresh folder.
CliRun cli_setup(const std::string& name, const Phantom& p) {
  CliRun r;
  r.dir = test::scratch_dir("labels-" + name);
  r.ct = r.dir / "ct.nii.gz";
  r.model = r.dir / "model.h5";
  r.log = r.dir / "log.txt";
  r.json = r.dir / "stdout.json";
  write_nifti(p.ct, r.ct);
  return r;
}

// `coxa prepare CT --labels SEG EXTRA --json`: stdout to r.json, the log (stderr) to r.log.
int prepare(const CliRun& r, const fs::path& labels, const std::string& extra) {
  const std::string cmd = std::string("\"") + COXA_BINARY + "\" prepare " + r.ct.string() +
                          " --labels " + labels.string() + " " + extra + " --out " +
                          r.model.string() + " --json >" + r.json.string() + " 2>" + r.log.string();
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

Eigen::Vector3d head_centre_lps(const h5::File& f) {
  const auto frame = f.read_f64("/model/hip_frame").data;
  return Eigen::Vector3d(frame[3], frame[7], frame[11]);
}

// ---- (a) on the CT's grid ----

TEST(ExternalLabels, TotalSegmentatorNiftiOnTheCtGridGivesThePhantomsHead) {
  const Phantom p = make();
  const CliRun r = cli_setup("nifti-ct-grid", p);
  const fs::path seg = r.dir / "segmentations.nii.gz";
  write_nifti(relabelled(p.truth, ts_hip_right, ts_femur_right), seg);
  ASSERT_EQ(prepare(r, seg, "--side right"), 0) << file_text(r.log);

  const h5::File f = h5::File::open_read(r.model);
  EXPECT_LT((head_centre_lps(f) - p.anatomy.head_center_lps).norm(), 0.5);
  EXPECT_NEAR(f.read_scalar_f64("/model/head_radius_mm"), p.anatomy.head_radius_mm, 0.5);
  EXPECT_NEAR(f.read_scalar_f64("/model/coverage/lce_deg"), p.spec.lce_deg, 2.0);
  // On the CT's grid the labels are used as is: exactly the phantom's truth.
  const LabelVolume stored = read_labels(f);
  EXPECT_EQ(differing(stored, p.truth), 0);
  EXPECT_EQ(f.attr_string("/model/labels", "segmentation_method"), "external_labels");
  EXPECT_EQ(f.attr_string("/model/labels", "label_file_format"), "nifti");
  EXPECT_EQ(f.attr_string("/model/labels", "label_mapping"), "totalsegmentator-v2-numbers");
  EXPECT_EQ(f.attr_double("/model/labels", "femur_label"), ts_femur_right);
  EXPECT_EQ(f.attr_double("/model/labels", "pelvis_label"), ts_hip_right);
  EXPECT_EQ(f.attr_double("/model/labels", "resampled_to_ct"), 0.0);
  const auto source = f.attr_string("/model", "source");
  ASSERT_TRUE(source.has_value());
  EXPECT_NE(source->find("external labels (nifti)"), std::string::npos) << *source;
  const std::string json = file_text(r.json);
  EXPECT_NE(json.find("\"segmentation\": {\"method\": \"external_labels\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"femur_label\": 76"), std::string::npos) << json;
  // Neither the label file's name nor its folder reaches the outputs.
  for (const std::string& out : {file_text(r.model), json})
    EXPECT_EQ(out.find("segmentations"), std::string::npos);
}

TEST(ExternalLabels, OwnSegmentationIsRecordedAsSuch) {
  const Phantom p = make();
  const CliRun r = cli_setup("own-segmentation", p);
  ASSERT_EQ(test::run_coxa("prepare " + r.ct.string() + " --out " + r.model.string() + " --json",
                           r.json.string()),
            0);
  const h5::File f = h5::File::open_read(r.model);
  EXPECT_EQ(f.attr_string("/model/labels", "segmentation_method"), "coxa");
  EXPECT_EQ(f.attr_double("/model/labels", "bone_threshold_hu"), 200.0);
  EXPECT_NE(file_text(r.json).find("\"method\": \"coxa\""), std::string::npos);
}

TEST(ExternalLabels, LeftHipTakesTheLeftLabels) {
  const Phantom p = make(Side::left);
  const fs::path dir = test::scratch_dir("labels-left");
  // Both sides' numbers present: the right ones in the decoy block, which the left hip ignores.
  write_nifti(relabelled(p.truth, ts_hip_left, ts_femur_left, ts_femur_right), dir / "seg.nii");
  LabelImportOptions o;
  o.side = Side::left;
  LabelImportReport report;
  const LabelVolume labels = import_labels(dir / "seg.nii", p.ct.geometry, o, &report);
  EXPECT_EQ(differing(labels, p.truth), 0);
  EXPECT_EQ(report.femur.value, ts_femur_left);
  EXPECT_EQ(report.pelvis.value, ts_hip_left);
  EXPECT_FALSE(report.resampled);
  EXPECT_EQ(report.femur.ct_voxels, count(p.truth, label_femur));
  const JointModel model = prepare_from_ct(p.ct, labels, Side::left, JointSurfaceConfig{});
  EXPECT_LT((model.hip_to_patient.block<3, 1>(0, 3) - p.anatomy.head_center_lps).norm(), 0.5);
  const Eigen::Matrix3d axes = model.hip_to_patient.topLeftCorner<3, 3>();
  EXPECT_NEAR(axes.determinant(), -1.0, 1e-9);  // a left hip is mirrored into the hip frame
}

// ---- (b) other grids ----

TEST(ExternalLabels, CroppedShiftedGridIsResampledExactly) {
  // A crop of the CT's own grid around the bones (origin on a CT voxel centre): nearest
  // neighbour must give back the truth voxel for voxel.
  const Phantom p = make();
  std::array<std::int64_t, 3> lo{1 << 30, 1 << 30, 1 << 30}, hi{-1, -1, -1};
  const auto& d = p.truth.geometry.dims;
  for (std::int64_t k = 0; k < d[2]; ++k)
    for (std::int64_t j = 0; j < d[1]; ++j)
      for (std::int64_t i = 0; i < d[0]; ++i)
        if (p.truth.at(i, j, k) != label_background) {
          const std::array<std::int64_t, 3> x{i, j, k};
          for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], x[a]), hi[a] = std::max(hi[a], x[a]);
        }
  VolumeGeometry crop = p.truth.geometry;
  for (int a = 0; a < 3; ++a) crop.dims[a] = hi[a] - lo[a] + 1;
  crop.origin_mm = p.truth.geometry.to_lps(Eigen::Vector3d(lo[0], lo[1], lo[2]));
  ASSERT_LT(crop.voxel_count(), p.truth.geometry.voxel_count());
  const LabelVolume cropped = on_grid(p.truth, crop);
  const fs::path dir = test::scratch_dir("labels-crop");
  NrrdFile f;
  f.geometry = crop;
  f.values = layer_values(cropped, ts_hip_right, ts_femur_right);
  write_nrrd(f, dir / "crop.nrrd");
  LabelImportReport report;
  const LabelVolume labels = import_labels(dir / "crop.nrrd", p.ct.geometry, {}, &report);
  EXPECT_TRUE(report.resampled);
  EXPECT_EQ(report.format, "nrrd");
  EXPECT_EQ(labels.geometry.dims, p.ct.geometry.dims);
  EXPECT_EQ(differing(labels, p.truth), 0);
}

TEST(ExternalLabels, GridWithinOnePercentOfAVoxelIsTheCtsOwn) {
  // Float-stored or rounded header values move a grid by far less than 1 % of a voxel: used as
  // is. A third of a voxel is another grid, resampled (and rounding still finds each voxel).
  const Phantom p = make();
  const fs::path dir = test::scratch_dir("labels-same-grid");
  for (const double shift_voxels : {0.004, 0.33}) {
    NrrdFile f;
    f.geometry = p.truth.geometry;
    f.geometry.origin_mm += shift_voxels * p.truth.geometry.spacing_mm.x() * Eigen::Vector3d(1, -1, 1);
    f.values = layer_values(p.truth, ts_hip_right, ts_femur_right);
    write_nrrd(f, dir / "shifted.nrrd");
    LabelImportReport report;
    const LabelVolume labels = import_labels(dir / "shifted.nrrd", p.ct.geometry, {}, &report);
    EXPECT_EQ(report.resampled, shift_voxels > 0.01) << shift_voxels;
    EXPECT_EQ(differing(labels, p.truth), 0) << shift_voxels;
    EXPECT_EQ(labels.geometry.origin_mm, p.ct.geometry.origin_mm);
  }
}

TEST(ExternalLabels, CoarserShiftedRotatedGridGivesNearlyTheSameModel) {
  const Phantom p = make();
  const CliRun r = cli_setup("rotated", p);
  // Reference: the labels on the CT's grid.
  const fs::path same = r.dir / "same.nii.gz";
  write_nifti(relabelled(p.truth, ts_hip_right, ts_femur_right), same);
  ASSERT_EQ(prepare(r, same, ""), 0) << file_text(r.log);
  const h5::File ref = h5::File::open_read(r.model);
  const Eigen::Vector3d ref_centre = head_centre_lps(ref);
  const double ref_radius = ref.read_scalar_f64("/model/head_radius_mm");
  const double ref_lce = ref.read_scalar_f64("/model/coverage/lce_deg");

  // A grid of 1.1 x 1.2 x 1.3 mm, turned 12 degrees about an oblique axis and shifted by a
  // fraction of a voxel, covering the CT's field of view.
  VolumeGeometry g;
  g.spacing_mm = Eigen::Vector3d(1.1, 1.2, 1.3);
  g.direction = Eigen::AngleAxisd(12.0 * std::numbers::pi / 180.0, Eigen::Vector3d(1, -2, 3).normalized()).toRotationMatrix();
  const VolumeGeometry& ct = p.ct.geometry;
  const Eigen::Vector3d centre = ct.to_lps(0.5 * Eigen::Vector3d(ct.dims[0] - 1, ct.dims[1] - 1, ct.dims[2] - 1));
  const double extent_mm = ct.spacing_mm.maxCoeff() * static_cast<double>(*std::max_element(ct.dims.begin(), ct.dims.end()));
  for (int a = 0; a < 3; ++a) g.dims[a] = static_cast<std::int64_t>(std::ceil(1.2 * extent_mm / g.spacing_mm[a]));
  g.origin_mm = centre - g.direction * g.spacing_mm.cwiseProduct(
                             0.5 * Eigen::Vector3d(g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1)) +
                Eigen::Vector3d(0.37, -0.21, 0.44);
  NrrdFile f;
  f.geometry = g;
  f.values = layer_values(on_grid(p.truth, g), ts_hip_right, ts_femur_right);
  const fs::path other = r.dir / "rotated.nrrd";
  write_nrrd(f, other);
  fs::remove(r.model);
  ASSERT_EQ(prepare(r, other, ""), 0) << file_text(r.log);
  const h5::File m = h5::File::open_read(r.model);
  EXPECT_EQ(m.attr_double("/model/labels", "resampled_to_ct"), 1.0);
  EXPECT_LT((head_centre_lps(m) - ref_centre).norm(), 0.3);
  EXPECT_NEAR(m.read_scalar_f64("/model/head_radius_mm"), ref_radius, 0.3);
  EXPECT_NEAR(m.read_scalar_f64("/model/coverage/lce_deg"), ref_lce, 1.5);
  EXPECT_LT((head_centre_lps(m) - p.anatomy.head_center_lps).norm(), 0.5);
  EXPECT_NEAR(m.read_scalar_f64("/model/head_radius_mm"), p.anatomy.head_radius_mm, 0.5);
  // The resampled labels stay close to the truth: twice through nearest neighbour moves a
  // bone's surface by at most about a coarse voxel, so most of each bone agrees.
  const LabelVolume stored = read_labels(m);
  for (const std::uint8_t bone : {label_pelvis, label_femur}) {
    std::int64_t both = 0;
    for (std::size_t n = 0; n < stored.data.size(); ++n)
      both += stored.data[n] == bone && p.truth.data[n] == bone;
    const double dice = 2.0 * static_cast<double>(both) /
                        static_cast<double>(count(stored, bone) + count(p.truth, bone));
    EXPECT_GT(dice, 0.9) << "label " << int(bone);
  }
}

TEST(ExternalLabels, RotatedGridIsPlacedAlikeFromNiftiNrrdAndMetaImage) {
  // One oblique label grid written in the three formats (NIfTI's RAS affine, NRRD's LPS space
  // directions, MetaImage's TransformMatrix): each must land on the same CT voxels. NIfTI's
  // float32 affine may move a voxel centre by ~1e-5 mm, which can flip a rare tie.
  const Phantom p = make();
  VolumeGeometry g = p.truth.geometry;
  g.spacing_mm = Eigen::Vector3d(0.9, 1.0, 1.1);
  g.direction = Eigen::AngleAxisd(0.4, Eigen::Vector3d(2, 1, -1).normalized()).toRotationMatrix();
  for (int a = 0; a < 3; ++a) g.dims[a] = 150;
  const VolumeGeometry& ct = p.ct.geometry;
  const Eigen::Vector3d centre = ct.to_lps(0.5 * Eigen::Vector3d(ct.dims[0] - 1, ct.dims[1] - 1, ct.dims[2] - 1));
  g.origin_mm = centre - g.direction * g.spacing_mm.cwiseProduct(Eigen::Vector3d::Constant(74.5));
  const LabelVolume oblique = on_grid(p.truth, g);
  const fs::path dir = test::scratch_dir("labels-oblique-formats");
  NrrdFile f;
  f.geometry = g;
  f.values = layer_values(oblique, ts_hip_right, ts_femur_right);
  write_nrrd(f, dir / "oblique.nrrd");
  HuVolume numbers;
  numbers.geometry = g;
  numbers.data.assign(f.values.begin(), f.values.end());
  write_nifti(numbers, dir / "oblique.nii.gz");
  write_metaimage(numbers, dir / "oblique.mha");
  const LabelVolume from_nrrd = import_labels(dir / "oblique.nrrd", ct, {});
  EXPECT_GT(count(from_nrrd, label_femur), count(p.truth, label_femur) / 2);
  EXPECT_LE(differing(import_labels(dir / "oblique.nii.gz", ct, {}), from_nrrd), 10);
  EXPECT_EQ(differing(import_labels(dir / "oblique.mha", ct, {}), from_nrrd), 0);
}

TEST(ExternalLabels, MetaImageAndDetachedNrrdAreRead) {
  const Phantom p = make();
  const fs::path dir = test::scratch_dir("labels-formats");
  write_metaimage(relabelled(p.truth, ts_hip_right, ts_femur_right), dir / "seg.mha");
  LabelImportReport report;
  EXPECT_EQ(differing(import_labels(dir / "seg.mha", p.ct.geometry, {}, &report), p.truth), 0);
  EXPECT_EQ(report.format, "metaimage");
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.type = "int16";
  f.values = layer_values(p.truth, ts_hip_right, ts_femur_right);
  f.detached = true;
  write_nrrd(f, dir / "seg.nhdr");
  EXPECT_EQ(differing(import_labels(dir / "seg.nhdr", p.ct.geometry, {}, &report), p.truth), 0);
  EXPECT_EQ(report.format, "nrrd");
}

// ---- (c) Slicer .seg.nrrd ----

TEST(ExternalLabels, SlicerSegNrrd3dFindsTheSegmentsByName) {
  const Phantom p = make();
  const CliRun r = cli_setup("seg3d", p);
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.values = layer_values(p.truth, 5, 3);  // pelvis 5, femur 3
  f.values[0] = 1;                         // a voxel of the decoy segment (no bone there)
  f.segments = {{"Segment_1", "sacrum", 0, 1}, {"femur_right", "femur_right", 0, 3},
                {"hip_right", "hip_right", 0, 5}};
  const fs::path seg = r.dir / "Segmentation.seg.nrrd";
  write_nrrd(f, seg);
  ASSERT_EQ(prepare(r, seg, "--side right"), 0) << file_text(r.log);
  const h5::File m = h5::File::open_read(r.model);
  EXPECT_EQ(m.attr_string("/model/labels", "label_file_format"), "slicer-seg-nrrd");
  EXPECT_EQ(m.attr_string("/model/labels", "label_mapping"), "segment-names");
  EXPECT_EQ(m.attr_double("/model/labels", "femur_label"), 3.0);
  EXPECT_EQ(m.attr_double("/model/labels", "pelvis_label"), 5.0);
  EXPECT_EQ(m.attr_string("/model/labels", "femur_segment"), "femur_right");
  EXPECT_EQ(m.attr_string("/model/labels", "pelvis_segment"), "hip_right");
  EXPECT_EQ(differing(read_labels(m), p.truth), 0);
  EXPECT_LT((head_centre_lps(m) - p.anatomy.head_center_lps).norm(), 0.5);
  EXPECT_NEAR(m.read_scalar_f64("/model/head_radius_mm"), p.anatomy.head_radius_mm, 0.5);
}

TEST(ExternalLabels, SlicerSegNrrd4dLayersWithOverlapAndStandardNames) {
  // Slicer writes one layer per component when segments overlap. Here the femur is label 1 of
  // layer 0, the hip bone label 1 of layer 1, and a "bone marrow" segment (label 2 of layer 1)
  // overlaps the femur; the names are Slicer's standard ones ("Right femur"), the IDs not
  // TotalSegmentator's.
  const Phantom p = make();
  const std::size_t n = p.truth.data.size();
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.layers = 2;
  f.values.assign(2 * n, 0.0);
  std::int64_t marrow = 0, overlap = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const std::uint8_t t = p.truth.data[v];
    if (t == label_femur) f.values[2 * v] = 1;
    if (t == label_pelvis) f.values[2 * v + 1] = 1;
    if (t == label_femur && (v % 97) == 0) f.values[2 * v + 1] = 2, ++marrow;
    // A few voxels that both say femur and pelvis (an overlap drawn by hand): femur wins.
    if (t == label_femur && (v % 1009) == 0) f.values[2 * v + 1] = 1, ++overlap;
  }
  ASSERT_GT(overlap, 10);
  f.segments = {{"Segment_1", "Right femur", 0, 1}, {"Segment_2", "right hip", 1, 1},
                {"Segment_3", "bone marrow", 1, 2}};
  const fs::path dir = test::scratch_dir("labels-seg4d");
  write_nrrd(f, dir / "layers.seg.nrrd");
  LabelImportReport report;
  const LabelVolume labels = import_labels(dir / "layers.seg.nrrd", p.ct.geometry, {}, &report);
  EXPECT_EQ(report.format, "slicer-seg-nrrd");
  EXPECT_EQ(report.file_layers, 2);
  EXPECT_EQ(report.femur.layer, 0);
  EXPECT_EQ(report.pelvis.layer, 1);
  EXPECT_EQ(report.femur.segment_name, "Right femur");
  EXPECT_EQ(report.pelvis.segment_name, "right hip");
  EXPECT_EQ(report.overlap_voxels, overlap);
  EXPECT_EQ(differing(labels, p.truth), 0);
  const JointModel model = prepare_from_ct(p.ct, labels, Side::right, JointSurfaceConfig{});
  EXPECT_LT((model.hip_to_patient.block<3, 1>(0, 3) - p.anatomy.head_center_lps).norm(), 0.5);
  EXPECT_NEAR(model.head_radius_mm, p.anatomy.head_radius_mm, 0.5);
}

TEST(ExternalLabels, OldSlicerLayersWithoutLabelValueKeys) {
  // Slicer before 4.11: one layer per segment, value 1, no _LabelValue / _Layer keys.
  const Phantom p = make();
  const std::size_t n = p.truth.data.size();
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.layers = 2;
  f.values.assign(2 * n, 0.0);
  for (std::size_t v = 0; v < n; ++v) {
    f.values[2 * v] = p.truth.data[v] == label_pelvis;
    f.values[2 * v + 1] = p.truth.data[v] == label_femur;
  }
  f.segments = {{"hip_right", "", -1, -1}, {"femur_right", "", -1, -1}};
  const fs::path dir = test::scratch_dir("labels-old-slicer");
  write_nrrd(f, dir / "old.seg.nrrd");
  LabelImportReport report;
  EXPECT_EQ(differing(import_labels(dir / "old.seg.nrrd", p.ct.geometry, {}, &report), p.truth), 0);
  EXPECT_EQ(report.femur.layer, 1);
  EXPECT_EQ(report.pelvis.layer, 0);
}

// ---- (d) --label overrides ----

TEST(ExternalLabels, LabelOptionsOverrideTheMapping) {
  const Phantom p = make();
  const CliRun r = cli_setup("override", p);
  // Femur 7, pelvis 3, and TotalSegmentator's femur_right number on a decoy block: the default
  // mapping would find no hip bone (78) and refuse; the overrides pick the right labels.
  const fs::path seg = r.dir / "custom.nii.gz";
  write_nifti(relabelled(p.truth, 3, 7, ts_femur_right), seg);
  EXPECT_EQ(prepare(r, seg, ""), 3);
  EXPECT_FALSE(fs::exists(r.model));
  ASSERT_EQ(prepare(r, seg, "--label femur=7 --label pelvis=3"), 0) << file_text(r.log);
  const h5::File m = h5::File::open_read(r.model);
  EXPECT_EQ(m.attr_string("/model/labels", "label_mapping"), "command-line");
  EXPECT_EQ(m.attr_double("/model/labels", "femur_label"), 7.0);
  EXPECT_EQ(m.attr_double("/model/labels", "pelvis_label"), 3.0);
  EXPECT_EQ(differing(read_labels(m), p.truth), 0);
}

TEST(ExternalLabels, TotalSegmentatorV1FileNeedsTheV1NumbersAndSaysSo) {
  const Phantom p = make();
  const fs::path dir = test::scratch_dir("labels-v1");
  // v1 numbered femur_right 89, hip_right 91.
  write_nifti(relabelled(p.truth, 91, 89, 0), dir / "v1.nii.gz");
  try {
    import_labels(dir / "v1.nii.gz", p.ct.geometry, {});
    FAIL() << "a v1 file read with v2's numbers was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("label 76 (femur_right in TotalSegmentator v2's numbering)"), std::string::npos) << m;
    EXPECT_NE(m.find("89 ("), std::string::npos) << m;  // what the file holds
    EXPECT_NE(m.find("--label femur=89 --label pelvis=91"), std::string::npos) << m;
  }
  LabelImportOptions o;
  add_label_option("femur=89", o);
  add_label_option("pelvis=91", o);
  EXPECT_EQ(differing(import_labels(dir / "v1.nii.gz", p.ct.geometry, o), p.truth), 0);
}

TEST(ExternalLabels, SegmentNamesOverrideInASegNrrd) {
  const Phantom p = make();
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.values = layer_values(p.truth, 2, 1);
  f.segments = {{"Segment_1", "thigh bone", 0, 1}, {"Segment_2", "Os coxae", 0, 2}};
  const fs::path dir = test::scratch_dir("labels-names");
  write_nrrd(f, dir / "named.seg.nrrd");
  // No TotalSegmentator name: refused, listing the segments.
  try {
    import_labels(dir / "named.seg.nrrd", p.ct.geometry, {});
    FAIL() << "segments without TotalSegmentator names were accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("femur_right"), std::string::npos) << m;
    EXPECT_NE(m.find("'thigh bone' (label 1, layer 0)"), std::string::npos) << m;
  }
  LabelImportOptions o;
  add_label_option("femur=Thigh Bone", o);  // names match without case and separators
  add_label_option("pelvis=2", o);          // a number selects the segment with that label
  LabelImportReport report;
  EXPECT_EQ(differing(import_labels(dir / "named.seg.nrrd", p.ct.geometry, o, &report), p.truth), 0);
  EXPECT_EQ(report.femur.segment_name, "thigh bone");
  // Chosen by its number, the segment's name (any text) is not kept for the outputs.
  EXPECT_EQ(report.pelvis.segment_name, "");
  EXPECT_NE(report.pelvis.description.find("'Os coxae' (label 2, layer 0)"), std::string::npos);
  // A name in a plain file is refused, pointing at label numbers.
  write_nifti(relabelled(p.truth, 2, 1, 0), dir / "plain.nii");
  LabelImportOptions by_name;
  add_label_option("femur=femur_right", by_name);
  EXPECT_THROW(import_labels(dir / "plain.nii", p.ct.geometry, by_name), InputError);
}

TEST(ExternalLabels, AmbiguousNumberInALayeredFileIsRefused) {
  const Phantom p = make();
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.layers = 2;
  f.values.assign(2 * p.truth.data.size(), 0.0);
  for (std::size_t v = 0; v < p.truth.data.size(); ++v) {
    f.values[2 * v] = p.truth.data[v] == label_femur;
    f.values[2 * v + 1] = p.truth.data[v] == label_pelvis;
  }
  f.segments = {{"a", "femur_right", 0, 1}, {"b", "hip_right", 1, 1}};
  const fs::path dir = test::scratch_dir("labels-ambiguous");
  write_nrrd(f, dir / "a.seg.nrrd");
  LabelImportOptions o;
  add_label_option("femur=1", o);
  try {
    import_labels(dir / "a.seg.nrrd", p.ct.geometry, o);
    FAIL() << "label 1 of two layers was accepted as the femur";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("matches 2 segments"), std::string::npos) << e.what();
  }
}

TEST(ExternalLabels, LabelOptionSyntax) {
  LabelImportOptions o;
  add_label_option("femur=76", o);
  add_label_option("pelvis=hip_right", o);
  ASSERT_TRUE(o.femur && o.pelvis);
  EXPECT_EQ(o.femur->value, 76);
  EXPECT_FALSE(o.pelvis->value.has_value());
  EXPECT_EQ(o.pelvis->name, "hip_right");
  for (const char* bad : {"femur", "femur=", "knee=3", "femur=0", "femur=-2", "femur=1.5",
                          "femur=+3", "femur=99999999999999999999", "=3", "pelvis=a,b"}) {
    LabelImportOptions fresh;
    EXPECT_THROW(add_label_option(bad, fresh), ConfigError) << bad;
  }
  EXPECT_THROW(add_label_option("femur=3", o), ConfigError);  // given twice
}

// ---- (e) refusals through the command line ----

TEST(ExternalLabels, NoFemurOnTheRequestedSideExitsThree) {
  const Phantom p = make();
  const CliRun r = cli_setup("wrong-side", p);
  const fs::path seg = r.dir / "left.nii.gz";
  write_nifti(relabelled(p.truth, ts_hip_left, ts_femur_left), seg);  // a left hip's labels
  EXPECT_EQ(prepare(r, seg, "--side right"), 3);
  EXPECT_FALSE(fs::exists(r.model));
  const std::string log = file_text(r.log);
  EXPECT_NE(log.find("label 76 (femur_right"), std::string::npos) << log;
  EXPECT_NE(log.find("label 78 (hip_right"), std::string::npos) << log;
  EXPECT_NE(log.find("labels 25 ("), std::string::npos) << log;  // what the file holds
  EXPECT_NE(log.find("75 ("), std::string::npos) << log;
  EXPECT_NE(log.find("--side left"), std::string::npos) << log;
}

TEST(ExternalLabels, LabelsOutsideTheCtExitThree) {
  const Phantom p = make();
  const CliRun r = cli_setup("outside", p);
  HuVolume far = relabelled(p.truth, ts_hip_right, ts_femur_right);
  far.geometry.origin_mm += Eigen::Vector3d(0, 0, 600);  // another scan's coordinates
  write_nifti(far, r.dir / "far.nii.gz");
  EXPECT_EQ(prepare(r, r.dir / "far.nii.gz", ""), 3);
  EXPECT_FALSE(fs::exists(r.model));
  EXPECT_NE(file_text(r.log).find("does not overlap the CT"), std::string::npos) << file_text(r.log);

  // Overlapping boxes, but the bones (near the volume's centre) lie beyond the CT's edge.
  HuVolume shifted = relabelled(p.truth, ts_hip_right, ts_femur_right);
  shifted.geometry.origin_mm.x() += 0.75 * p.ct.geometry.spacing_mm.x() * p.ct.geometry.dims[0];
  write_nifti(shifted, r.dir / "shifted.nii.gz");
  EXPECT_EQ(prepare(r, r.dir / "shifted.nii.gz", ""), 3);
  EXPECT_FALSE(fs::exists(r.model));
  EXPECT_NE(file_text(r.log).find("lie inside the CT's field of view; expected at least 50 %"),
            std::string::npos)
      << file_text(r.log);
}

TEST(ExternalLabels, MalformedLabelOptionsExitTwo) {
  const Phantom p = make();
  const CliRun r = cli_setup("malformed", p);
  const fs::path seg = r.dir / "seg.nii.gz";
  write_nifti(relabelled(p.truth, ts_hip_right, ts_femur_right), seg);
  for (const char* bad : {"--label femur", "--label knee=3", "--label femur=1.5",
                          "--label femur=0", "--label femur=3 --label femur=4"}) {
    EXPECT_EQ(prepare(r, seg, bad), 2) << bad;
    EXPECT_FALSE(fs::exists(r.model)) << bad;
  }
  // --label without --labels, and --labels without a CT.
  EXPECT_EQ(test::run_coxa("prepare " + r.ct.string() + " --label femur=3 --out " + r.model.string()), 2);
  EXPECT_EQ(test::run_coxa("prepare --labels " + seg.string() + " --acetabulum " + seg.string() +
                           " --head-sphere 0,0,0,20 --out " + r.model.string()),
            2);
  EXPECT_FALSE(fs::exists(r.model));
}

TEST(ExternalLabels, FileRefusalsNameTheProblem) {
  const Phantom p = make();
  const fs::path dir = test::scratch_dir("labels-bad-files");
  auto message = [&](const fs::path& file) -> std::string {
    try {
      import_labels(file, p.ct.geometry, {});
    } catch (const InputError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  std::ofstream(dir / "seg.png") << "not a label file";
  EXPECT_NE(message(dir / "seg.png").find("expected .nii, .nii.gz, .nrrd"), std::string::npos);
  std::ofstream(dir / "garbage.nii.gz") << "not a nifti file";
  EXPECT_NE(message(dir / "garbage.nii.gz").find("label file"), std::string::npos);
  EXPECT_NE(message(dir / "missing.nrrd").find("does not exist"), std::string::npos);

  // Interpolated labels (float values between labels).
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.type = "float";
  f.values = layer_values(p.truth, ts_hip_right, ts_femur_right);
  ASSERT_EQ(f.values[0], 0.0);  // a background voxel
  f.values[0] = 37.5;
  write_nrrd(f, dir / "float.nrrd");
  EXPECT_NE(message(dir / "float.nrrd").find("a voxel holds 37.5; expected whole-number labels"),
            std::string::npos) << message(dir / "float.nrrd");
  // Whole-number floats are labels like any other.
  f.values[0] = 0;
  write_nrrd(f, dir / "float.nrrd");
  EXPECT_EQ(differing(import_labels(dir / "float.nrrd", p.ct.geometry, {}), p.truth), 0);

  // The CT itself given as the label file.
  write_nifti(p.ct, dir / "ct.nii.gz");
  EXPECT_NE(message(dir / "ct.nii.gz").find("distinct values; expected a label volume"),
            std::string::npos) << message(dir / "ct.nii.gz");

  // A header claiming a huge volume is refused before anything is allocated.
  std::ofstream(dir / "huge.nrrd", std::ios::binary)
      << "NRRD0004\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\n"
         "sizes: 100000 100000 1000\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
         "kinds: domain domain domain\nencoding: raw\nspace origin: (0,0,0)\n\n"
      << std::string(64, '\0');
  EXPECT_NE(message(dir / "huge.nrrd").find("expected at most 2^31"), std::string::npos)
      << message(dir / "huge.nrrd");
}

TEST(ExternalLabels, HeaderFieldsOfTheLabelFileNeverReachTheOutputs) {
  const Phantom p = make();
  const CliRun r = cli_setup("identity", p);
  NrrdFile f;
  f.geometry = p.truth.geometry;
  f.values = layer_values(p.truth, 2, 1);
  f.segments = {{"femur_right", "femur_right", 0, 1}, {"hip_right", "hip_right", 0, 2}};
  f.extra_lines = {"PatientName:=DOE^JANE", "PatientID:=MRN-99887766",
                   "Segment0_Description:=drawn for JANE DOE", "Segment2_Name:=JANE DOE"};
  const fs::path seg = r.dir / "DOE_JANE.seg.nrrd";
  write_nrrd(f, seg);
  ASSERT_EQ(prepare(r, seg, ""), 0) << file_text(r.log);
  for (const fs::path& out : {r.model, r.json}) {
    const std::string bytes = file_text(out);
    ASSERT_FALSE(bytes.empty()) << out;
    for (const char* secret : {"DOE", "JANE", "MRN-99887766"})
      EXPECT_EQ(bytes.find(secret), std::string::npos) << secret << " found in " << out;
  }
  // A segment chosen by its number is recorded by its number only, whatever its name.
  f.segments = {{"s1", "JANE DOE's femur", 0, 1}, {"s2", "JANE DOE's hip", 0, 2}};
  f.extra_lines.clear();
  write_nrrd(f, seg);
  fs::remove(r.model);
  ASSERT_EQ(prepare(r, seg, "--label femur=1 --label pelvis=2"), 0) << file_text(r.log);
  EXPECT_EQ(h5::File::open_read(r.model).attr_double("/model/labels", "femur_label"), 1.0);
  for (const fs::path& out : {r.model, r.json})
    EXPECT_EQ(file_text(out).find("JANE"), std::string::npos) << out;
}

}  // namespace
}  // namespace coxa
