// CT to model.h5 (`coxa prepare CT`): read a DICOM series, segment, fit the head, mesh the
// joint surface, measure coverage, write model.h5 — for a phantom of 128^2 x 112 (smoke) up
// to a scanner's 512 x 512 x 250 at 0.75 mm. The DICOM series is written once, outside the
// timing. Stage times are reported as counters (seconds).
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>

#include "coxa/ct_io.hpp"
#include "coxa/ct_prepare.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/model_file.hpp"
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

BENCHMARK(BM_PrepareCt)
    ->Args({128, 112})
    ->Args({256, 200})
    ->Args({512, 250})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(1);

}  // namespace

BENCHMARK_MAIN();
