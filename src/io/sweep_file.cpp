// The /sweep group's writer and reader (io/sweep_file.hpp).
#include "io/sweep_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "coxa/error.hpp"
#include "io/disk_space.hpp"

namespace coxa {

namespace {

using h5::hsize;

struct Quantity {
  const char* name;
  const char* units;
};
// The per-pose float quantities in the order of docs/hdf5-layout.md.
constexpr Quantity kFloat[] = {{"peak_pressure_mpa", "MPa"},  {"mean_pressure_mpa", "MPa"},
                               {"contact_area_mm2", "mm^2"},  {"lce_deg", "deg"},
                               {"ace_deg", "deg"},            {"head_coverage_pct", "%"},
                               {"acetabular_index_deg", "deg"}, {"extrusion_index_pct", "%"},
                               {"anterior_wall_pct", "%"},    {"posterior_wall_pct", "%"},
                               {"acetabular_version_deg", "deg"}};

double value_of(const PoseOutcome& o, std::size_t q) {
  switch (q) {
    case 0:
      return o.peak_pressure_mpa;
    case 1:
      return o.mean_pressure_mpa;
    case 2:
      return o.contact_area_mm2;
    case 3:
      return o.coverage.lce_deg;
    case 4:
      return o.coverage.ace_deg;
    case 5:
      return o.coverage.head_coverage_pct;
    case 6:
      return o.coverage.acetabular_index_deg;
    case 7:
      return o.coverage.extrusion_index_pct;
    case 8:
      return o.coverage.anterior_wall_pct;
    case 9:
      return o.coverage.posterior_wall_pct;
    default:
      return o.coverage.acetabular_version_deg;
  }
}

// Every coverage measure as (name, field), for the optimum's and the baseline's attributes.
std::string at(const char* name) { return std::string("/sweep/") + name; }

}  // namespace

std::vector<hsize> sweep_dims(const PoseGrid& g) {
  std::vector<hsize> d;
  for (std::size_t n : g.shape()) d.push_back(n);
  return d;
}

h5::Storage sweep_storage(const PoseGrid& g) {
  const std::vector<hsize> dims = sweep_dims(g);
  const std::size_t rank = dims.size();
  const hsize last = std::max<hsize>(dims.back(), 1);
  // A chunk of whole rows (the last, fastest axis) of about 8k values: few chunks, cheap
  // partial writes. The 2-D grid gets (rows, nl) as before.
  std::vector<hsize> chunk(rank, 1);
  chunk.back() = rank == 1 ? std::clamp<hsize>(dims[0], 1, 8192) : dims.back();
  if (rank >= 2) chunk[rank - 2] = std::clamp<hsize>(8192 / last, 1, std::max<hsize>(dims[rank - 2], 1));
  return h5::Storage{chunk, 4};
}

void for_each_row_piece(const PoseGrid& g, std::size_t first, std::size_t count,
                        const RowPieceWriter& write) {
  const std::size_t last = g.axes().back().values.size();
  std::size_t i = 0;
  while (i < count) {
    const std::vector<std::size_t> idx = g.multi_index(first + i);
    const std::size_t len = std::min(last - idx.back(), count - i);
    const std::vector<hsize> offset(idx.begin(), idx.end());
    std::vector<hsize> extent(idx.size(), 1);
    extent.back() = len;
    write(offset, extent, i, len);
    i += len;
  }
}

SweepWriter::SweepWriter(h5::File& file, PoseGrid grid, std::size_t triangles, bool fields)
    : file_(file), grid_(std::move(grid)), triangles_(triangles), fields_(fields), maps_(file, grid_) {
  if (grid_.rank() == 0) throw IoError("sweep writer: a grid without axes");
  if (const GridAxis* a = grid_.axis(Motion::anterior_deg)) anterior_ = a->values;
  if (const GridAxis* l = grid_.axis(Motion::lateral_deg)) lateral_ = l->values;
  for (const GridAxis& a : grid_.axes())
    file_.write(std::string("/sweep/") + motion_name(a.motion), a.values, {a.values.size()},
                motion_unit(a.motion));
  // Why: no HDF5 dimension-scale API in our wrapper; this names the axes, in order, for readers.
  file_.set_attr("/sweep", "dimensions", grid_.dimensions_text());
  const std::vector<hsize> dims = sweep_dims(grid_);
  const std::size_t rank = dims.size();
  const hsize last = std::max<hsize>(dims.back(), 1);
  const h5::Storage storage = sweep_storage(grid_);
  for (const Quantity& q : kFloat) {
    file_.create_f64(at(q.name), dims, q.units, storage);
    maps_.add_f64(at(q.name));
  }
  file_.create_i32("/sweep/iterations", dims, "1", storage);
  maps_.add_i32("/sweep/iterations");
  file_.create_i32("/sweep/status", dims, "", storage);
  maps_.add_i32("/sweep/status");
  file_.set_attr("/sweep/status", "names", solve_status_names());
  if (fields_) {
    // A chunk of (1, .., k, m) under 512 KiB stays inside HDF5's default 1 MiB chunk cache, so
    // a chunk split between two sweep chunks is not recompressed from disk.
    const hsize m = std::max<std::size_t>(triangles_, 1);
    const hsize k = std::clamp<hsize>(131072 / m, 1, last);
    std::vector<hsize> fdims = dims, fchunk(rank, 1);
    fdims.push_back(triangles_);
    fchunk.back() = k;
    fchunk.push_back(m);
    file_.create_f32("/sweep/pressure_mpa", fdims, "MPa", h5::Storage{fchunk, 4});
  }
  const std::size_t n = poses();
  peak_.assign(n, std::numeric_limits<double>::quiet_NaN());
  lce_.assign(n, std::numeric_limits<double>::quiet_NaN());
  coverage_.assign(n, Coverage::unknown());
  status_.assign(n, static_cast<std::int32_t>(SolveStatus::no_springs));
}

void SweepWriter::write_chunk(const SweepChunk& chunk) {
  const std::size_t count = chunk.outcomes.size();
  if (chunk.first_pose != written_ || chunk.first_pose + count > poses())
    throw IoError(fmt::format("sweep writer: chunk at pose {} of {} arrives after pose {}",
                              chunk.first_pose, count, written_));
  if (fields_ && chunk.pressure_mpa.size() != count * triangles_)
    throw IoError("sweep writer: the chunk's pressure fields do not match the model");
  // Room for the chunk before HDF5 is handed it: a dataset whose chunks cannot reach a full
  // disk crashes HDF5 when it is closed (issue #16), so a full disk must be found here. The
  // bound is uncompressed: 256 B of per-pose values (about 110 B today, load cases included:
  // docs/limits.md) and the pressure maps.
  const std::uint64_t chunk_bytes =
      count * (256 + (fields_ ? triangles_ * sizeof(float) : 0));
  require_free_bytes(file_.path(), chunk_bytes,
                     fmt::format("poses {}..{} of the sweep file", chunk.first_pose, chunk.first_pose + count));
  const std::size_t iterations_map = std::size(kFloat), status_map = iterations_map + 1;
  for (std::size_t i = 0; i < count; ++i) {
    const PoseOutcome& o = chunk.outcomes[i];
    const std::size_t flat = chunk.first_pose + i;
    peak_[flat] = o.peak_pressure_mpa;
    lce_[flat] = o.coverage.lce_deg;
    coverage_[flat] = o.coverage;
    status_[flat] = static_cast<std::int32_t>(o.status);
    if (o.status != SolveStatus::ok) ++failed_;
    for (std::size_t q = 0; q < std::size(kFloat); ++q) maps_.push(q, value_of(o, q));
    maps_.push(iterations_map, static_cast<std::int32_t>(o.iterations));
    maps_.push(status_map, static_cast<std::int32_t>(o.status));
  }
  maps_.commit(count);
  // The pressure maps, one hyperslab per row piece (their chunks are k poses of one row).
  if (fields_)
    for_each_row_piece(grid_, chunk.first_pose, count,
                       [&](const std::vector<hsize>& offset, const std::vector<hsize>& extent,
                           std::size_t i, std::size_t len) {
      std::vector<float> p(
          chunk.pressure_mpa.begin() + static_cast<std::ptrdiff_t>(i * triangles_),
          chunk.pressure_mpa.begin() + static_cast<std::ptrdiff_t>((i + len) * triangles_));
      // Why: a failed pose has no pressure map; NaN says so instead of a plausible zero.
      for (std::size_t j = 0; j < len; ++j)
        if (chunk.outcomes[i + j].status != SolveStatus::ok)
          std::fill_n(p.begin() + static_cast<std::ptrdiff_t>(j * triangles_), triangles_,
                      std::numeric_limits<float>::quiet_NaN());
      std::vector<hsize> foffset = offset, fextent = extent;
      foffset.push_back(0);
      fextent.push_back(triangles_);
      file_.write_slab("/sweep/pressure_mpa", p, foffset, fextent);
    });
  written_ += count;
}

OptimumSearch SweepWriter::optimum_search(const std::vector<std::uint8_t>* admissible) const {
  OptimumSearch q;
  q.grid = &grid_;
  q.anterior_deg = &anterior_;
  q.lateral_deg = &lateral_;
  q.peak_pressure_mpa = &peak_;
  q.status = &status_;
  q.lce_deg = &lce_;
  q.admissible = admissible;
  return q;
}

void SweepWriter::write_limits(const Admissibility& a, const CoverageLimits& limits) {
  if (a.broken_limit.size() != poses())
    throw IoError(fmt::format("sweep writer: broken limits for {} poses in a grid of {}",
                              a.broken_limit.size(), poses()));
  file_.write("/sweep/broken_limit", a.broken_limit, sweep_dims(grid_), "");
  std::string names, applied;
  const std::vector<std::string> all = coverage_limit_names();
  for (std::size_t k = 0; k < all.size(); ++k) {
    names += fmt::format("{}{}:{}", k ? "," : "", k, all[k]);
    const auto limit = static_cast<CoverageLimit>(k);
    if (a.applied[k]) applied += (applied.empty() ? "" : "; ") + limit_text(limits, limit);
  }
  file_.set_attr("/sweep/broken_limit", "names", "-1:none," + names);
  file_.set_attr("/sweep/broken_limit", "limits", applied.empty() ? std::string("none") : applied);
}

void SweepWriter::write_result(const SweepOptimum& opt, const ContactResult& baseline,
                               const Coverage& cov, const std::vector<std::uint8_t>& zone,
                               double zone_margin_pct) {
  if (written_ != poses())
    throw IoError(fmt::format("sweep writer: {} of {} poses written", written_, poses()));
  file_.create_group("/sweep/optimum");
  file_.set_attr("/sweep/optimum", "found", static_cast<std::int64_t>(opt.found ? 1 : 0));
  file_.set_attr("/sweep/optimum", "candidates", static_cast<std::int64_t>(opt.candidates));
  file_.set_attr("/sweep/optimum", "excluded_by_constraint",
                 static_cast<std::int64_t>(opt.excluded));
  if (opt.found) {
    file_.set_attr("/sweep/optimum", "anterior_deg", opt.anterior_deg);
    file_.set_attr("/sweep/optimum", "lateral_deg", opt.lateral_deg);
    // Every other swept motion of the optimum, and its flat index (N-D grids only: the 2-D
    // default keeps its layout).
    for (const GridAxis& a : grid_.axes())
      if (a.motion != Motion::anterior_deg && a.motion != Motion::lateral_deg)
        file_.set_attr("/sweep/optimum", motion_name(a.motion), motion_value(opt.pose, a.motion));
    if (!grid_.is_plane())
      file_.set_attr("/sweep/optimum", "flat_index", static_cast<std::int64_t>(opt.index));
    file_.set_attr("/sweep/optimum", "peak_pressure_mpa", opt.peak_pressure_mpa);
    file_.set_attr("/sweep/optimum", "lce_deg", opt.lce_deg);
    for (std::size_t k = 0; k < kCoverageLimitCount; ++k) {
      const auto l = static_cast<CoverageLimit>(k);
      file_.set_attr("/sweep/optimum", to_string(l), coverage_measure(coverage_[opt.index], l));
    }
  }
  const bool ok = baseline.status == SolveStatus::ok;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  file_.create_group("/sweep/baseline");
  file_.set_attr("/sweep/baseline", "anterior_deg", 0.0);
  file_.set_attr("/sweep/baseline", "lateral_deg", 0.0);
  file_.set_attr("/sweep/baseline", "peak_pressure_mpa", ok ? baseline.peak_pressure_mpa : nan);
  file_.set_attr("/sweep/baseline", "mean_pressure_mpa", ok ? baseline.mean_pressure_mpa : nan);
  file_.set_attr("/sweep/baseline", "contact_area_mm2", ok ? baseline.contact_area_mm2 : nan);
  for (std::size_t k = 0; k < kCoverageLimitCount; ++k) {
    const auto l = static_cast<CoverageLimit>(k);
    file_.set_attr("/sweep/baseline", to_string(l), coverage_measure(cov, l));
  }
  file_.set_attr("/sweep/baseline", "iterations", static_cast<std::int64_t>(baseline.iterations));
  file_.set_attr("/sweep/baseline", "status", static_cast<std::int64_t>(baseline.status));
  file_.set_attr("/sweep/baseline", "status_name", to_string(baseline.status));
  if (zone.size() != poses())
    throw IoError(fmt::format("sweep writer: a low-pressure zone of {} poses for a grid of {}", zone.size(), poses()));
  file_.write("/sweep/low_pressure_zone", zone, sweep_dims(grid_), "1");
  file_.set_attr("/sweep/low_pressure_zone", "margin_pct", zone_margin_pct);
}

bool holds_sweep(const h5::File& file) { return file.exists(at(kFloat[0].name)); }

bool holds_complete_sweep(const h5::File& file) {
  return holds_sweep(file) && file.exists("/sweep/optimum");
}

namespace {
std::string dims_text(const std::vector<hsize>& dims) {
  std::string s = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? "," : "") + std::to_string(dims[i]);
  return s + ")";
}

// Throws InputError naming the file, the dataset and both shapes unless `dims` is `expected`:
// a map drawn against axes of another length would put every value at the wrong pose.
void require_shape(const h5::File& f, const std::string& path, const std::vector<hsize>& dims,
                   const std::vector<hsize>& expected, const std::string& why) {
  if (dims == expected) return;
  throw InputError(fmt::format("sweep file '{}': dataset '{}' has shape {}; expected {} ({})",
                               f.path().string(), path, dims_text(dims), dims_text(expected), why));
}
}  // namespace

PoseGrid read_sweep_grid(const h5::File& f) {
  const std::string dims =
      f.attr_string("/sweep", "dimensions").value_or("anterior_deg, lateral_deg");
  std::vector<GridAxis> axes;
  std::size_t from = 0;
  while (from <= dims.size()) {
    const std::size_t comma = std::min(dims.find(',', from), dims.size());
    std::string name = dims.substr(from, comma - from);
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    const std::optional<Motion> m = motion_from_name(name);
    if (!m)
      throw InputError(fmt::format("sweep file '{}': /sweep attribute dimensions = '{}' names "
                                   "axis '{}'; expected motions of anterior_deg, lateral_deg, "
                                   "axial_deg, medial_mm, distal_mm, anterior_mm",
                                   f.path().string(), dims, name));
    const std::string path = std::string("/sweep/") + motion_name(*m);
    const auto values = f.read_f64(path);
    require_shape(f, path, values.dims, {values.data.size()}, "a 1-D axis");
    axes.push_back({*m, values.data});
    from = comma + 1;
  }
  try {
    return PoseGrid(std::move(axes));
  } catch (const ConfigError& e) {
    throw InputError(fmt::format("sweep file '{}': {}", f.path().string(), e.what()));
  }
}

void check_sweep_shapes(const h5::File& f) {
  const PoseGrid grid = read_sweep_grid(f);
  std::vector<hsize> shape;
  std::string names, counts;
  for (const GridAxis& a : grid.axes()) {
    shape.push_back(a.values.size());
    names += (names.empty() ? "" : " x ") + std::string(motion_name(a.motion));
    counts += (counts.empty() ? "" : " x ") + std::to_string(a.values.size());
  }
  const std::string axes = names + " = " + counts;
  for (const Quantity& q : kFloat) {
    if (!f.exists(at(q.name))) continue;
    require_shape(f, at(q.name), f.read_f64(at(q.name)).dims, shape, axes);
  }
  for (const char* name : {"/sweep/status", "/sweep/iterations"}) {
    if (f.exists(name)) require_shape(f, name, f.read_i32(name).dims, shape, axes);
  }
  if (f.exists("/sweep/low_pressure_zone"))
    require_shape(f, "/sweep/low_pressure_zone", f.read_u8("/sweep/low_pressure_zone").dims,
                  shape, axes);
  if (f.exists("/sweep/broken_limit"))
    require_shape(f, "/sweep/broken_limit", f.read_i32("/sweep/broken_limit").dims, shape, axes);
}

namespace {
// The index of the value of `values` nearest `v` (the first on ties).
std::size_t nearest(const std::vector<double>& values, double v) {
  std::size_t best = 0;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (std::abs(values[i] - v) < std::abs(values[best] - v)) best = i;
  return best;
}
}  // namespace

SweepFileSummary read_sweep_summary(const h5::File& f) {
  if (!holds_sweep(f)) throw InputError("the file holds no sweep (/sweep/peak_pressure_mpa)");
  check_sweep_shapes(f);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SweepFileSummary g;
  g.grid = read_sweep_grid(f);
  const int pa = g.grid.axis_position(Motion::anterior_deg), pl = g.grid.axis_position(Motion::lateral_deg);
  // A grid without one of the two rotations shows it as its one unmoved value.
  g.anterior_deg = pa >= 0 ? g.grid.axes()[static_cast<std::size_t>(pa)].values : std::vector<double>{0.0};
  g.lateral_deg = pl >= 0 ? g.grid.axes()[static_cast<std::size_t>(pl)].values : std::vector<double>{0.0};
  const std::vector<double> peak = f.read_f64(at(kFloat[0].name)).data;
  std::vector<std::uint8_t> zone;
  if (f.exists("/sweep/low_pressure_zone")) {
    zone = f.read_u8("/sweep/low_pressure_zone").data;
    g.zone_margin_pct = f.attr_double("/sweep/low_pressure_zone", "margin_pct").value_or(nan);
  }
  zone.resize(peak.size(), 0);
  g.optimum_found = f.attr_double("/sweep/optimum", "found").value_or(0) != 0 &&
                    f.attr_double("/sweep/optimum", "anterior_deg").has_value();
  // The grid pose nearest the optimum's motions (they are grid values, stored as doubles);
  // without an optimum, the pose nearest the unmoved one fixes the slice's other motions.
  std::vector<std::size_t> at_index(g.grid.rank());
  for (std::size_t d = 0; d < g.grid.rank(); ++d) {
    const GridAxis& a = g.grid.axes()[d];
    const double v = g.optimum_found ? f.attr_double("/sweep/optimum", motion_name(a.motion)).value_or(0.0) : 0.0;
    at_index[d] = nearest(a.values, v);
    if (g.optimum_found) set_motion(g.optimum_pose, a.motion, a.values[at_index[d]]);
  }
  if (g.optimum_found) {
    g.optimum_anterior_deg = *f.attr_double("/sweep/optimum", "anterior_deg");
    g.optimum_lateral_deg = *f.attr_double("/sweep/optimum", "lateral_deg");
    g.optimum_peak_pressure_mpa = f.attr_double("/sweep/optimum", "peak_pressure_mpa").value_or(nan);
    g.optimum_index = g.grid.flat_index(at_index);
  }
  // The anterior x lateral slice through at_index's other motions.
  const std::size_t na = g.anterior_deg.size(), nl = g.lateral_deg.size();
  for (std::size_t ia = 0; ia < na; ++ia)
    for (std::size_t il = 0; il < nl; ++il) {
      std::vector<std::size_t> idx = at_index;
      if (pa >= 0) idx[static_cast<std::size_t>(pa)] = ia;
      if (pl >= 0) idx[static_cast<std::size_t>(pl)] = il;
      const std::size_t flat = g.grid.flat_index(idx);
      g.slice_poses.push_back(flat);
      g.peak_pressure_mpa.push_back(peak[flat]);
      g.low_pressure_zone.push_back(zone[flat]);
    }
  if (g.optimum_found) {
    const std::size_t ia = pa >= 0 ? at_index[static_cast<std::size_t>(pa)] : 0;
    const std::size_t il = pl >= 0 ? at_index[static_cast<std::size_t>(pl)] : 0;
    g.optimum_slice_index = ia * nl + il;
  }
  if (!g.grid.is_plane())
    for (std::size_t d = 0; d < g.grid.rank(); ++d) {
      const GridAxis& a = g.grid.axes()[d];
      if (static_cast<int>(d) == pa || static_cast<int>(d) == pl) continue;
      g.slice_text += fmt::format("{}{} = {:g} {}", g.slice_text.empty() ? "" : ", ",
                                  motion_name(a.motion), a.values[at_index[d]], motion_unit(a.motion));
    }
  g.baseline_coverage = Coverage::unknown();
  for (std::size_t k = 0; k < kCoverageLimitCount; ++k) {
    const auto l = static_cast<CoverageLimit>(k);
    g.baseline_coverage.*coverage_field(l) =
        f.attr_double("/sweep/baseline", to_string(l)).value_or(nan);
  }
  g.has_fields = f.exists("/sweep/pressure_mpa");
  return g;
}

double read_sweep_value(const h5::File& f, const std::string& quantity, std::size_t flat_index) {
  const std::string path = "/sweep/" + quantity;
  if (!f.exists(path)) return std::numeric_limits<double>::quiet_NaN();
  const auto a = f.read_f64(path);
  return flat_index < a.data.size() ? a.data[flat_index] : std::numeric_limits<double>::quiet_NaN();
}

std::vector<float> read_sweep_fields(const h5::File& f) {
  if (!f.exists("/sweep/pressure_mpa")) return {};
  const auto a = f.read_f64("/sweep/pressure_mpa");
  return std::vector<float>(a.data.begin(), a.data.end());
}

}  // namespace coxa
