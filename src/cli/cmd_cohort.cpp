// `coxa cohort MANIFEST.csv --out DIR [--resume] [--strict] [--jobs N] [--max-cts N]
// [--shard i/n] [--backend auto|cpu|cuda]`: many patients from one manifest (docs/cohort.md).
#include <fmt/format.h>
#include <sys/prctl.h>
#include <unistd.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <semaphore>
#include <thread>

#include "cli/cohort_child.hpp"
#include "cli/commands.hpp"
#include "io/json_writer.hpp"
#include "pipeline/cohort_patient.hpp"
#include "cohort/manifest.hpp"
#include "cohort/mpi_world.hpp"
#include "cohort/patient_log.hpp"
#include "cohort/progress.hpp"
#include "cohort/runner.hpp"
#include "cohort/summary_file.hpp"
#include "coxa/error.hpp"

namespace coxa::cli {

namespace {

struct CohortOptions {
  std::string manifest, out, backend = "auto", shard;
  bool resume = false, strict = false;
  int jobs = 0, max_cts = 0;
  long long only_row = -1;  // set by the cohort for its child processes (cohort_child.hpp)
  long long parent_pid = 0;
};

struct Shard {
  std::size_t index = 0, count = 1;
};

Shard parse_shard(const std::string& text) {
  if (text.empty()) return {};
  Shard s;
  char slash = 0, extra = 0;
  long long i = -1, n = 0;
  if (std::sscanf(text.c_str(), "%lld%c%lld%c", &i, &slash, &n, &extra) != 3 || slash != '/' ||
      n < 1 || i < 0 || i >= n)
    throw ConfigError(fmt::format("--shard '{}': expected i/n with 0 <= i < n, e.g. 0/4", text));
  s.index = static_cast<std::size_t>(i);
  s.count = static_cast<std::size_t>(n);
  return s;
}

// The child's side: one row, in this process; the result goes to stdout for the parent.
int run_cohort_row(const CohortOptions& o, const GlobalOptions& g) {
  // Why: a killed cohort must not leave its patients running: they would race a --resume.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (o.parent_pid > 0 && ::getppid() != static_cast<pid_t>(o.parent_pid)) return 1;
  cohort::install_cohort_logging(true);
  const cohort::Manifest manifest = cohort::read_manifest(o.manifest);
  if (o.only_row >= static_cast<long long>(manifest.rows.size()))
    throw ConfigError(fmt::format("--only-row {}: the manifest has {} rows", o.only_row,
                                  manifest.rows.size()));
  pipeline::CohortContext ctx;
  ctx.out_dir = o.out;
  ctx.config_file = g.config_file;
  ctx.overrides = g.overrides;
  ctx.backend = o.backend;
  ctx.threads = std::max(1, g.threads);
  ctx.resume = o.resume;
  ctx.prepared = report_prepared;
  report_result(pipeline::run_cohort_patient(manifest.rows[static_cast<std::size_t>(o.only_row)], ctx));
  return 0;
}

// What a child is started with: the same manifest, folder, config and backend, this
// patient's share of the threads.
std::vector<std::string> child_args(const CohortOptions& o, const GlobalOptions& g, int threads) {
  std::vector<std::string> a = {"cohort", o.manifest, "--out", o.out, "--backend", o.backend,
                                "--threads", std::to_string(threads)};
  if (o.resume) a.push_back("--resume");
  a.insert(a.end(), {"--parent-pid", std::to_string(::getpid())});
  if (!g.config_file.empty()) a.insert(a.end(), {"--config", g.config_file});
  for (const auto& s : g.overrides) a.insert(a.end(), {"--set", s});
  return a;
}

int run_cohort(const CohortOptions& o, const GlobalOptions& g) {
  if (o.only_row >= 0) return run_cohort_row(o, g);
  refuse_output_over_input("cohort", o.out,
                           {{"manifest", o.manifest}, {"--config file", g.config_file}});
  const auto t0 = std::chrono::steady_clock::now();
  cohort::MpiWorld world;
  const bool coordinator = world.rank() == 0;
  cohort::install_cohort_logging(g.quiet || g.json || !coordinator);
  const cohort::Manifest manifest = cohort::read_manifest(o.manifest);
  const Config base = resolve_config(g);  // a bad --config or --set stops the cohort (exit 2)
  const Shard shard = parse_shard(o.shard);
  std::vector<std::size_t> rows;
  for (const auto& row : manifest.rows)
    if (row.index % shard.count == shard.index) rows.push_back(row.index);
  std::error_code ec;  // several ranks may create it at once: only the result matters
  std::filesystem::create_directories(o.out, ec);
  if (!std::filesystem::is_directory(o.out))
    throw IoError(fmt::format("cannot create the output folder {}", o.out));

  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int budget = g.threads > 0 ? g.threads : cores;
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1, std::min<int>(budget, static_cast<int>(rows.size())));
  const int threads = std::max(1, budget / jobs);
  std::counting_semaphore<> ct_slots(o.max_cts > 0 ? o.max_cts : jobs);
  ChildCommand child;
  child.executable = std::filesystem::read_symlink("/proc/self/exe");
  child.args = child_args(o, g, threads);
  child.out_dir = o.out;
  child.ct_slots = &ct_slots;
  if (coordinator)
    spdlog::info("cohort: {} of {} patients{}, {} at a time ({} threads each), {} rank{}",
                 rows.size(), manifest.rows.size(),
                 shard.count > 1 ? fmt::format(" (shard {}/{})", shard.index, shard.count) : "",
                 jobs, threads, world.size(), world.size() > 1 ? "s" : "");

  cohort::CohortProgress progress(
      coordinator ? cohort::progress_mode(g.quiet || g.json) : cohort::ProgressMode::quiet,
      rows.size());
  std::vector<cohort::PatientResult> results;
  try {
    results = cohort::run_rows(
        rows, jobs, [&](std::size_t i) { return run_patient_in_child(manifest.rows[i], child); },
        [&](std::size_t, const cohort::PatientResult& r) { progress.patient_done(r); }, world);
    if (!coordinator) return 0;
    for (std::size_t k = 0; k < rows.size(); ++k)  // a result lost its id only to an internal throw
      if (results[k].patient_id.empty()) results[k].patient_id = manifest.rows[rows[k]].patient_id;
    const std::string stem =
        shard.count > 1 ? fmt::format("cohort_summary.shard-{}-of-{}", shard.index, shard.count)
                        : std::string("cohort_summary");
    std::string backend;
    for (const auto& r : results)
      if (!r.backend.empty() && backend.find(r.backend) == std::string::npos)
        backend += (backend.empty() ? std::string() : std::string(",")) + r.backend;
    cohort::write_summary(o.out, stem, results, to_toml(base), backend.empty() ? "cpu" : backend);
    const auto failed = static_cast<std::size_t>(
        std::count_if(results.begin(), results.end(), [](const auto& r) { return !r.ok; }));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string csv = (std::filesystem::path(o.out) / (stem + ".csv")).string();
    const std::string h5 = (std::filesystem::path(o.out) / (stem + ".h5")).string();
    spdlog::info("cohort: {} patients, {} failed, {:.1f} s; summary {}", results.size(), failed,
                 seconds, csv);
    JsonObject j;
    j.integer("patients", static_cast<long long>(results.size()))
        .integer("failed", static_cast<long long>(failed))
        .num("seconds", seconds)
        .num("patients_per_hour", seconds > 0 ? 3600.0 * static_cast<double>(results.size()) / seconds : 0.0)
        .integer("ranks", world.size())
        .integer("jobs", jobs)
        .str("summary_csv", csv)
        .str("summary_h5", h5);
    print_json(g, j.text());
    return o.strict && failed > 0 ? static_cast<int>(ExitCode::no_answer) : 0;
  } catch (const std::exception& e) {
    // Why: the other ranks wait on this one; end them all rather than leave them hanging.
    if (world.size() > 1) {
      spdlog::critical("rank {}: {}", world.rank(), e.what());
      world.abort(1);
    }
    throw;
  }
}

}  // namespace

void register_cohort(CLI::App& app, GlobalOptions& global, std::function<int()>& run) {
  auto o = std::make_shared<CohortOptions>();
  CLI::App* cmd = app.add_subcommand(
      "cohort",
      "Many patients from one manifest: prepare, analysis, sweep and optimum for each\n"
      "  coxa cohort patients.csv --out cohort/ [--resume]\n"
      "  mpirun -np 4 coxa cohort patients.csv --out cohort/   (built with MPI)\n"
      "Manifest columns: patient_id, ct, side, body_mass_kg, then any section.key overrides\n"
      "(docs/cohort.md). Failed patients are recorded and the cohort goes on (exit 0).");
  cmd->add_option("manifest", o->manifest, "Manifest CSV (header row; one row per patient)")
      ->required();
  cmd->add_option("--out", o->out, "Output folder: one folder per patient and the summary")
      ->required();
  cmd->add_flag("--resume", o->resume,
                "Skip patients whose outputs are complete and valid; redo the rest");
  cmd->add_flag("--strict", o->strict, "Exit 4 when any patient failed");
  cmd->add_option("--jobs", o->jobs, "Patients processed at once on this process (0 = cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-cts", o->max_cts,
                  "CTs loaded and segmented at once, bounding memory (0 = --jobs)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--shard", o->shard,
                  "Process only rows with index % n == i (i/n, 0-based), for job arrays; "
                  "writes cohort_summary.shard-i-of-n.{csv,h5}");
  cmd->add_option("--backend", o->backend, "Sweep backend: auto | cpu | cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  cmd->add_option("--only-row", o->only_row, "Internal: run one manifest row in this process")
      ->group("");  // hidden: how the cohort starts each patient's process
  cmd->add_option("--parent-pid", o->parent_pid, "Internal: the cohort process")->group("");
  add_global_options(*cmd, global);
  cmd->callback([o, &global, &run] { run = [o, &global] { return run_cohort(*o, global); }; });
}

}  // namespace coxa::cli
