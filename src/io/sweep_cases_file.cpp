// /sweep/cases: the per-case maps of a sweep with several load cases (io/sweep_cases_file.hpp).
#include "io/sweep_cases_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "coxa/error.hpp"
#include "io/sweep_file.hpp"

namespace coxa {

namespace {
using h5::hsize;
std::string group(const std::string& name) { return "/sweep/cases/" + name; }
// The per-pose float maps of a case, in the order of docs/hdf5-layout.md.
constexpr const char* kMaps[] = {"peak_pressure_mpa", "mean_pressure_mpa", "contact_area_mm2"};
constexpr const char* kUnits[] = {"MPa", "MPa", "mm^2"};
double value_of(const PoseOutcome& o, int q) {
  return q == 0 ? o.peak_pressure_mpa : q == 1 ? o.mean_pressure_mpa : o.contact_area_mm2;
}
}  // namespace

SweepCasesWriter::SweepCasesWriter(h5::File& file, const std::vector<LoadCaseParams>& cases,
                                   LoadObjective objective, PoseGrid grid)
    : file_(file), grid_(std::move(grid)), maps_(file, grid_) {
  const std::vector<hsize> dims = sweep_dims(grid_);
  const h5::Storage storage = sweep_storage(grid_);
  file_.create_group("/sweep/cases");
  file_.set_attr("/sweep/cases", "objective", to_string(objective));
  std::string names;
  for (const LoadCaseParams& c : cases) names += (names.empty() ? "" : ", ") + c.name;
  file_.set_attr("/sweep/cases", "names", names);  // in case order: the index of case_outcomes
  for (const LoadCaseParams& c : cases) {
    const std::string g = group(c.name);
    file_.create_group(g);
    file_.set_attr(g, "preset", c.load.preset);
    file_.set_attr(g, "weight", c.weight);
    file_.set_attr(g, "magnitude_n", c.load.magnitude_n);
    file_.write(g + "/force_n", std::vector<double>{c.load.force_n.x(), c.load.force_n.y(), c.load.force_n.z()}, {3}, "N");
    file_.write(g + "/direction", std::vector<double>{c.load.direction.x(), c.load.direction.y(), c.load.direction.z()}, {3}, "1");
    for (int q = 0; q < 3; ++q) {
      file_.create_f64(g + "/" + kMaps[q], dims, kUnits[q], storage);
      maps_.add_f64(g + "/" + kMaps[q]);
    }
    file_.create_i32(g + "/status", dims, "", storage);
    maps_.add_i32(g + "/status");
    file_.set_attr(g + "/status", "names", solve_status_names());
    names_.push_back(c.name);
    peak_.emplace_back(grid_.pose_count(), std::numeric_limits<double>::quiet_NaN());
  }
}

void SweepCasesWriter::write_chunk(const SweepChunk& chunk) {
  const std::size_t count = chunk.outcomes.size();
  if (chunk.case_outcomes.size() != names_.size() || chunk.first_pose != written_)
    throw IoError(fmt::format("sweep cases writer: a chunk at pose {} with {} cases; expected pose {} "
                              "and {} cases",
                              chunk.first_pose, chunk.case_outcomes.size(), written_, names_.size()));
  for (std::size_t k = 0; k < names_.size(); ++k) {
    const std::vector<PoseOutcome>& o = chunk.case_outcomes[k];
    for (std::size_t i = 0; i < count; ++i) peak_[k][chunk.first_pose + i] = o[i].peak_pressure_mpa;
    for (const PoseOutcome& p : o) {
      for (int q = 0; q < 3; ++q) maps_.push(4 * k + static_cast<std::size_t>(q), value_of(p, q));
      maps_.push(4 * k + 3, static_cast<std::int32_t>(p.status));
    }
  }
  maps_.commit(count);
  written_ += count;
}

void SweepCasesWriter::write_result(bool optimum_found, std::size_t optimum_flat,
                                    const std::vector<ContactResult>& baseline) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < names_.size(); ++k) {
    const std::string g = group(names_[k]);
    file_.set_attr(g, "optimum_peak_pressure_mpa", optimum_found ? peak_[k][optimum_flat] : nan);
    const bool ok = k < baseline.size() && baseline[k].status == SolveStatus::ok;
    file_.set_attr(g, "baseline_peak_pressure_mpa", ok ? baseline[k].peak_pressure_mpa : nan);
    if (k < baseline.size()) file_.set_attr(g, "baseline_status", to_string(baseline[k].status));
  }
}

std::vector<SweepFileCase> read_sweep_cases(const h5::File& f, std::string* objective) {
  std::vector<SweepFileCase> out;
  if (!f.exists("/sweep/cases")) return out;
  if (objective) *objective = f.attr_string("/sweep/cases", "objective").value_or("");
  const std::string names = f.attr_string("/sweep/cases", "names").value_or("");
  std::size_t start = 0;
  while (start < names.size()) {
    std::size_t end = names.find(", ", start);
    if (end == std::string::npos) end = names.size();
    SweepFileCase c;
    c.name = names.substr(start, end - start);
    c.peak_pressure_mpa = f.read_f64(group(c.name) + "/peak_pressure_mpa").data;
    c.status = f.read_i32(group(c.name) + "/status").data;
    c.weight = f.attr_double(group(c.name), "weight").value_or(1.0);
    out.push_back(std::move(c));
    start = end + 2;
  }
  return out;
}

}  // namespace coxa
