// `coxa demo [--out DIR]`: the pipeline on the bundled sample, a synthetic hip CT (phantom):
// phantom CT written as a DICOM series -> read back -> segmented -> joint model -> pre-op
// analysis under the configured load (default: the seed's one-legged stance).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "cli/analysis_summary.hpp"
#include "cli/commands.hpp"
#include "cli/prepare_ct.hpp"
#include "coxa/ct_io.hpp"
#include "coxa/error.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/model_file.hpp"
#include "coxa/phantom.hpp"
#include "report/report.hpp"

namespace coxa::cli {

namespace {
struct DemoOptions {
  std::string out = "coxa-demo";
  double lce_deg = 15.0;  // borderline dysplastic: the case an osteotomy is planned for
};

int run_demo(const DemoOptions& o, const GlobalOptions& g) {
  const Config config = resolve_config(g);
  const std::filesystem::path dir(o.out);
  std::filesystem::create_directories(dir);
  PhantomSpec spec;
  spec.lce_deg = o.lce_deg;
  spec.nx = spec.ny = 200;
  spec.nz = 180;
  PhantomTruth truth;
  const HuVolume volume = make_phantom(spec, &truth);
  const auto ct_dir = dir / "phantom-ct";
  if (std::filesystem::exists(ct_dir)) std::filesystem::remove_all(ct_dir);
  write_dicom_series(volume, ct_dir);
  spdlog::info("wrote the phantom CT (right hip, LCE {} deg) as a DICOM series in {}",
               truth.lce_deg, ct_dir.string());
  const auto model_path = dir / "model.h5";
  GlobalOptions quiet_json = g;
  quiet_json.json = false;  // the demo prints one summary of its own
  run_prepare_ct(CtPrepareRequest{ct_dir.string(), "", "right", model_path.string()}, quiet_json);
  const JointModel model = read_model(h5::File::open_read(model_path));
  const auto result_path = dir / "result.h5";
  const AnalysisRun run = analyze_model(model, config, result_path, "demo");
  log_analysis(run);
  const ContactResult& r = run.result;
  const Coverage cov = model.coverage.value_or(Coverage{});
  if (g.json) {
    JsonObject j = analysis_json(run);
    j.num("lce_deg_measured", cov.lce_deg)
        .num("lce_deg_phantom", truth.lce_deg)
        .str("ct", ct_dir.string())
        .str("model", model_path.string())
        .str("result", result_path.string());
    print_json(g, j.text());
  } else if (!g.quiet) {
    std::cout << fmt::format(
        "coxa demo: synthetic right hip CT, LCE {:.0f} deg by construction\n"
        "  CT              {} ({} x {} x {} voxels, DICOM)\n"
        "  femoral head    radius {:.2f} mm\n"
        "  coverage        LCE {:.1f} deg, ACE {:.1f} deg, acetabular index {:.1f} deg, "
        "head coverage {:.0f} %\n"
        "  joint surface   {} triangles\n"
        "  load            {} preset, {:.0f} N on the pelvis\n"
        "  status          {}\n"
        "  peak pressure   {:.3f} MPa\n"
        "  mean pressure   {:.3f} MPa\n"
        "  contact area    {:.0f} mm^2\n"
        "  files           {}, {}\n",
        truth.lce_deg, ct_dir.string(), volume.geometry.dims[0], volume.geometry.dims[1],
        volume.geometry.dims[2], model.head_radius_mm, cov.lce_deg, cov.ace_deg,
        cov.acetabular_index_deg, cov.head_coverage_pct, model.surface.size(), run.load.preset,
        run.load.magnitude_n, to_string(r.status), r.peak_pressure_mpa, r.mean_pressure_mpa,
        r.contact_area_mm2, model_path.string(), result_path.string());
  }
  const auto report = report::write_report(result_path, dir / "report", {model_path});
  if (!g.quiet) (g.json ? std::cerr : std::cout) << "  report          " << report.html.string() << "\n";
  return r.status == SolveStatus::ok ? 0 : static_cast<int>(ExitCode::no_answer);
}
}  // namespace

void register_demo(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Run the whole pipeline on the bundled sample (a synthetic hip CT)\n"
              "  coxa demo --out coxa-demo");
  cmd->add_option("--out", o->out, "Output folder (default: coxa-demo)");
  cmd->add_option("--lce", o->lce_deg, "Lateral centre-edge angle of the sample, deg")
      ->check(CLI::Range(0.0, 50.0));
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_demo(*o, global); }; });
}

}  // namespace coxa::cli
