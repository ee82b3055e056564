// `coxa demo [--out DIR]`: the seed's study end to end on the bundled sample, a synthetic
// dysplastic hip CT (phantom): phantom CT written as a DICOM series -> read back -> segmented
// -> joint model -> pre-op analysis under the configured load (default: the seed's one-legged
// stance) -> the osteotomy sweep over the configured grid -> the optimum and the
// low-pressure zone, printed as the seed reports them.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <iostream>
#include <unistd.h>

#include "cli/analysis_summary.hpp"
#include "cli/commands.hpp"
#include "cli/prepare_ct.hpp"
#include "cli/sweep_case.hpp"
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
  double lce_deg = 10.0;  // dysplastic: the case a periacetabular osteotomy is planned for
  std::string backend = "auto";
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
  if (r.status != SolveStatus::ok) return static_cast<int>(ExitCode::no_answer);

  // The osteotomy sweep (the seed's virtual surgery) over the configured grid.
  SweepCaseRequest rq;
  rq.model_path = model_path.string();
  rq.out_path = (dir / "sweep.h5").string();
  rq.config = config;
  rq.backend = o.backend;
  rq.threads = g.threads;
  rq.command = "demo";
  rq.progress = g.quiet || g.json ? ProgressStyle::none
                : isatty(2)       ? ProgressStyle::bar
                                  : ProgressStyle::log_lines;
  const SweepCaseResult sw = run_sweep_case(rq);
  const SweepOptimum& opt = sw.optimum;
  // The low-pressure zone's extent over the grid.
  std::size_t zone_poses = 0;
  double a_lo = 1e300, a_hi = -1e300, l_lo = 1e300, l_hi = -1e300;
  const std::size_t nl = sw.lateral_deg.size();
  for (std::size_t i = 0; i < sw.low_pressure_zone.size(); ++i)
    if (sw.low_pressure_zone[i]) {
      ++zone_poses;
      a_lo = std::min(a_lo, sw.anterior_deg[i / nl]);
      a_hi = std::max(a_hi, sw.anterior_deg[i / nl]);
      l_lo = std::min(l_lo, sw.lateral_deg[i % nl]);
      l_hi = std::max(l_hi, sw.lateral_deg[i % nl]);
    }
  // The seed's figures for this patient: heat map, pressure before and at the optimum, 3-D view.
  const auto report = report::write_report(rq.out_path, dir / "report", {model_path});
  if (g.json) {
    JsonObject j = analysis_json(run);
    const JsonObject optimum = optimum_json(opt);
    j.num("lce_deg_measured", cov.lce_deg)
        .num("lce_deg_phantom", truth.lce_deg)
        .integer("poses", static_cast<long long>(sw.poses))
        .integer("failed_poses", static_cast<long long>(sw.failed_poses))
        .num("reduction_pct", sw.reduction_pct)
        .integer("low_pressure_zone_poses", static_cast<long long>(zone_poses))
        .str("backend", sw.backend)
        .str("ct", ct_dir.string())
        .str("model", model_path.string())
        .str("result", result_path.string())
        .str("sweep", rq.out_path)
        .str("report", report.html.string());
    if (opt.found)
      j.object("optimum", optimum);
    else
      j.null("optimum");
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
        "pre-operative (no osteotomy)\n"
        "  peak pressure   {:.3f} MPa\n"
        "  mean pressure   {:.3f} MPa\n"
        "  contact area    {:.0f} mm^2\n",
        truth.lce_deg, ct_dir.string(), volume.geometry.dims[0], volume.geometry.dims[1],
        volume.geometry.dims[2], model.head_radius_mm, cov.lce_deg, cov.ace_deg,
        cov.acetabular_index_deg, cov.head_coverage_pct, model.surface.size(), run.load.preset,
        run.load.magnitude_n, r.peak_pressure_mpa, r.mean_pressure_mpa, r.contact_area_mm2);
    std::cout << fmt::format(
        "osteotomy sweep   {} poses (anterior {}..{} deg x lateral {}..{} deg), {} failed, "
        "{:.1f} s on {}\n",
        sw.poses, sw.anterior_deg.front(), sw.anterior_deg.back(), sw.lateral_deg.front(),
        sw.lateral_deg.back(), sw.failed_poses, sw.seconds, sw.device);
    if (opt.found) {
      std::cout << fmt::format(
          "  optimal rotation   anterior {:g} deg, lateral {:g} deg{}\n"
          "  post-op peak       {:.3f} MPa ({:.1f} % below the pre-operative {:.3f} MPa)\n"
          "  LCE                {:.1f} deg before, {:.1f} deg after\n"
          "  low-pressure zone  {} poses within {:g} % of the optimum: anterior {:g}..{:g} deg, "
          "lateral {:g}..{:g} deg\n",
          opt.anterior_deg, opt.lateral_deg,
          config.sweep.lce_deg_max ? fmt::format(" (LCE limited to {:g} deg)", *config.sweep.lce_deg_max)
                                   : std::string(),
          opt.peak_pressure_mpa, sw.reduction_pct, r.peak_pressure_mpa, sw.baseline_coverage.lce_deg,
          opt.lce_deg, zone_poses, config.sweep.zone_margin_pct, a_lo, a_hi, l_lo, l_hi);
    } else {
      std::cout << "  no pose of the sweep meets the coverage limit\n";
    }
    std::cout << fmt::format("  files              {}, {}, {}\n", model_path.string(),
                             result_path.string(), rq.out_path);
    std::cout << fmt::format("  report             {}\n", report.html.string());
  }
  return opt.found ? 0 : static_cast<int>(ExitCode::no_answer);
}
}  // namespace

void register_demo(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "The seed's study on the bundled sample (a synthetic dysplastic hip CT): CT -> model ->\n"
              "  pre-op analysis -> osteotomy sweep -> optimum\n"
              "  coxa demo --out coxa-demo");
  cmd->add_option("--out", o->out, "Output folder (default: coxa-demo)");
  cmd->add_option("--lce", o->lce_deg, "Lateral centre-edge angle of the sample, deg (default 10)")
      ->check(CLI::Range(0.0, 50.0));
  cmd->add_option("--backend", o->backend, "Compute backend of the sweep: auto, cpu or cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_demo(*o, global); }; });
}

}  // namespace coxa::cli
