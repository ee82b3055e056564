// CT to model.h5 (`coxa prepare CT`): read a DICOM series, segment, fit the head, mesh the
// joint surface, measure coverage, write model.h5 — for a phantom of 128^2 x 112 (smoke) up
// to a scanner's 512 x 512 x 250 at 0.75 mm. The DICOM series is written once, outside the
// timing. Stage times are reported as counters (seconds).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <filesystem>

#include "coxa/ct_io.hpp"
#include "coxa/ct_prepare.hpp"
#include "io/hdf5_file.hpp"
#include "io/model_file.hpp"
#include "coxa/phantom.hpp"
#include "coxa/segmentation.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void BM_PrepareCt(benchmark::State& state) {
  coxa::PhantomSpec spec;
  spec.nx = spec.ny = state.range(0);
  spec.nz = state.range(1);
  spec.spacing_xy_mm = spec.spacing_z_mm = spec.nx >= 512 ? 0.75 : (spec.nx >= 200 ? 0.75 : 1.0);
  const fs::path dir = fs::temp_directory_path() / ("coxa-bench-ct-" + std::to_string(spec.nx));
  fs::remove_all(dir);
  coxa::write_dicom_series(coxa::make_phantom(spec), dir / "ct");
  double t_read = 0, t_seg = 0, t_geom = 0, t_write = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    const coxa::CtImage ct = coxa::read_ct(dir / "ct");
    t_read = since(t0);
    t0 = Clock::now();
    const coxa::LabelVolume labels = coxa::segment_hip(ct.hu, coxa::SegmentationOptions{});
    t_seg = since(t0);
    t0 = Clock::now();
    const coxa::JointModel model =
        coxa::prepare_from_ct(ct.hu, labels, coxa::Side::right, coxa::JointSurfaceConfig{});
    t_geom = since(t0);
    t0 = Clock::now();
    {
      coxa::h5::AtomicPath target(dir / "model.h5");
      coxa::h5::File file = coxa::h5::File::create(target.temp());
      coxa::write_model(file, model);
      coxa::write_labels(file, labels);
      file.close();
      target.commit();
    }
    t_write = since(t0);
    benchmark::DoNotOptimize(model.head_radius_mm);
  }
  state.counters["voxels"] = static_cast<double>(spec.nx * spec.ny * spec.nz);
  state.counters["read_s"] = t_read;
  state.counters["segment_s"] = t_seg;
  state.counters["geometry_s"] = t_geom;
  state.counters["write_s"] = t_write;
  fs::remove_all(dir);
}

// The real clinical CT (docs/real-data.md, found through COXA_DATA_DIR) through the user's whole
// path, coxa's own segmentation cutting pelvis and femur apart across the joint: as scanned
// (512 x 512 x 163 at 3 mm), and interpolated along z to 250 slices (a real-size scan of the
// same anatomy; the DICOM series written once, outside the timing).
void BM_PrepareRealCt(benchmark::State& state) {
  const char* env = std::getenv("COXA_DATA_DIR");
  const fs::path data = env && *env ? fs::path(env) : fs::path(COXA_SOURCE_DIR) / ".." / "shared" / "data";
  const fs::path series = data / "pelvic-reference-ct-002" / "dicom";
  if (!fs::exists(series)) {
    state.SkipWithError(("real data absent: set COXA_DATA_DIR to the folder holding " +
                         series.filename().string()).c_str());
    return;
  }
  coxa::CtImage real = coxa::read_ct(series);
  const std::int64_t nz = state.range(0);
  const fs::path dir = fs::temp_directory_path() / ("coxa-bench-real-" + std::to_string(nz));
  fs::remove_all(dir);
  if (nz != real.hu.geometry.dims[2]) {  // linear along z onto nz slices over the same extent
    const auto& g = real.hu.geometry;
    coxa::HuVolume out;
    out.geometry = g;
    out.geometry.dims[2] = nz;
    out.geometry.spacing_mm.z() = g.spacing_mm.z() * static_cast<double>(g.dims[2] - 1) / static_cast<double>(nz - 1);
    out.data.resize(static_cast<std::size_t>(out.geometry.voxel_count()));
    const std::int64_t plane = g.dims[0] * g.dims[1];
    for (std::int64_t k = 0; k < nz; ++k) {
      const double z = static_cast<double>(k) * static_cast<double>(g.dims[2] - 1) / static_cast<double>(nz - 1);
      const auto k0 = std::min<std::int64_t>(static_cast<std::int64_t>(z), g.dims[2] - 2);
      const double t = z - static_cast<double>(k0);
      for (std::int64_t v = 0; v < plane; ++v)
        out.data[static_cast<std::size_t>(k * plane + v)] = static_cast<std::int16_t>(std::lround(
            (1 - t) * real.hu.data[static_cast<std::size_t>(k0 * plane + v)] +
            t * real.hu.data[static_cast<std::size_t>((k0 + 1) * plane + v)]));
    }
    real.hu = std::move(out);
  }
  coxa::write_dicom_series(real.hu, dir / "ct");
  real = {};
  const fs::path model = dir / "model.h5";
  const std::string command = std::string("\"") + COXA_BINARY + "\" prepare " + (dir / "ct").string() +
                              " --side right --quiet --out " + model.string();
  for (auto _ : state) {
    if (std::system(command.c_str()) != 0) {
      state.SkipWithError("coxa prepare failed on the real CT");
      break;
    }
  }
  state.counters["voxels"] = static_cast<double>(512 * 512 * nz);
  fs::remove_all(dir);
}
BENCHMARK(BM_PrepareRealCt)->Arg(163)->Arg(250)->Unit(benchmark::kSecond)->Iterations(1);

BENCHMARK(BM_PrepareCt)
    ->Args({128, 112})
    ->Args({256, 200})
    ->Args({512, 250})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(1);

}  // namespace

BENCHMARK_MAIN();
