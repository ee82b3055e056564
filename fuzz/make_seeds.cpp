// coxa_fuzz_seeds OUT: writes the generated seed corpora, one folder per target, from coxa's
// own writers (so a seed is always what coxa writes today): OUT/nifti (.nii and .nii.gz),
// OUT/metaimage, OUT/stl (binary), OUT/model (a model.h5 of a small cap), OUT/dicom (one
// slice of the tiny phantom's series). The hand-written seeds (ASCII STL, PLY, OBJ, TOML) are
// in fuzz/corpus/.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "coxa/ct_io.hpp"
#include "coxa/mesh.hpp"
#include "fuzz_phantom.hpp"
#include "fuzz_support.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"

namespace fs = std::filesystem;

namespace {

// A spherical cap of radius 25 mm around the origin, its normals pointing at the centre:
// a valid joint surface of a few triangles.
coxa::JointModel small_model() {
  coxa::JointModel model;
  coxa::JointSurface& s = model.surface;
  const double r = 25.0;
  s.vertices_mm.push_back({0, 0, r});
  const int ring = 6;
  for (int i = 0; i < ring; ++i) {
    const double phi = 2 * M_PI * i / ring, theta = 0.5;
    s.vertices_mm.push_back({r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi),
                             r * std::cos(theta)});
  }
  for (int i = 0; i < ring; ++i) {
    s.triangles.push_back({0, 1 + i, 1 + (i + 1) % ring});
    const auto c = s.centroid(s.triangles.size() - 1);
    s.normal.push_back(-c.normalized());
    const double area = 0.5 * (s.vertex(i, 1) - s.vertex(i, 0)).cross(s.vertex(i, 2) - s.vertex(i, 0)).norm();
    s.area_mm2.push_back(area);
    s.thickness_mm.push_back(3.0);
  }
  model.head_radius_mm = 22.0;
  model.source_description = "fuzz seed";
  model.validate();
  return model;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: coxa_fuzz_seeds OUT_FOLDER\n");
    return 2;
  }
  const fs::path out = argv[1];
  for (const char* d : {"nifti", "metaimage", "stl", "model", "dicom"}) fs::create_directories(out / d);
  const coxa::HuVolume ct = coxa::fuzz::tiny_phantom();
  coxa::write_nifti(ct, out / "nifti" / "phantom.nii");
  coxa::write_nifti(ct, out / "nifti" / "phantom.nii.gz");
  coxa::write_metaimage(ct, out / "metaimage" / "phantom.mha");

  const coxa::JointModel model = small_model();
  coxa::TriangleMesh cap{model.surface.vertices_mm, model.surface.triangles};
  coxa::write_stl(cap, out / "stl" / "cap.stl");
  {
    coxa::h5::File f = coxa::h5::File::create(out / "model" / "model.h5");
    coxa::write_provenance(f, coxa::FileProvenance{"", "cpu", "cpu", "prepare"});
    coxa::write_model(f, model);
  }
  const fs::path series = out / "dicom-series";
  fs::remove_all(series);
  coxa::write_dicom_series(ct, series);
  fs::copy_file(series / "IM0002.dcm", out / "dicom" / "IM0002.dcm",
                fs::copy_options::overwrite_existing);
  fs::remove_all(series);
  return 0;
}
