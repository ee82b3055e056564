#include "report/report_data.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "coxa/error.hpp"
#include "coxa/hdf5_file.hpp"
#include "coxa/model_file.hpp"
#include "coxa/sweep.hpp"

namespace coxa::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The file's resolved config (root attribute config_toml) through the ordinary loader.
Config config_of(const h5::File& file) {
  const std::optional<std::string> text = file.attr_string("/", "config_toml");
  if (!text || text->empty()) {
    spdlog::warn("{} has no config_toml attribute: using the default config", file.path().string());
    return Config{};
  }
  const auto tmp = std::filesystem::temp_directory_path() /
                   fmt::format("coxa-report-config-{}.toml", static_cast<long>(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary);
    out << *text;
  }
  try {
    Config c = load_config(tmp, {});
    std::filesystem::remove(tmp);
    return c;
  } catch (...) {
    std::filesystem::remove(tmp);
    throw;
  }
}

Coverage nan_coverage() { return Coverage{kNaN, kNaN, kNaN, kNaN}; }

double grid_value(const h5::File& f, const std::string& path, std::size_t index) {
  if (!f.exists(path)) return kNaN;
  const auto a = f.read_f64(path);
  return index < a.data.size() ? a.data[index] : kNaN;
}

PoseMap make_map(const ReportData& d, const std::string& title, const Pose& pose) {
  PoseMap m;
  m.title = title;
  m.pose = pose;
  m.triangles = posed_triangles(d.model, d.fragment, pose);
  m.moves = d.fragment.triangle_moves;
  m.coverage = nan_coverage();
  return m;
}

// Solves the pose with the direct path and fills the map's pressure and totals.
void recompute(const ReportData& d, PoseMap& m) {
  std::vector<std::uint8_t> kept;
  const ContactResult r = solve_pose_direct(d.model, d.fragment, mechanics_params(d.config, d.model),
                                            d.config.joint_surface, m.pose, &kept);
  m.status = r.status;
  m.pressure_mpa = r.pressure_mpa;
  for (std::size_t e = 0; e < kept.size(); ++e)
    if (!kept[e]) m.pressure_mpa[e] = kNaN;
  m.peak_pressure_mpa = r.status == SolveStatus::ok ? r.peak_pressure_mpa : kNaN;
  m.mean_pressure_mpa = r.status == SolveStatus::ok ? r.mean_pressure_mpa : kNaN;
  m.contact_area_mm2 = r.status == SolveStatus::ok ? r.contact_area_mm2 : kNaN;
  m.source = "recomputed with the direct solver from the file's config";
}

// Marks the triangles that leave the joint surface at this pose (NaN pressure).
void mark_dropped(const ReportData& d, PoseMap& m) {
  std::vector<std::uint8_t> kept;
  (void)posed_model(d.model, d.fragment, m.pose, d.config.joint_surface, &kept);
  for (std::size_t e = 0; e < kept.size() && e < m.pressure_mpa.size(); ++e)
    if (!kept[e]) m.pressure_mpa[e] = kNaN;
}

}  // namespace

std::vector<std::array<Eigen::Vector3d, 3>> posed_triangles(const JointModel& model,
                                                            const Fragment& fragment,
                                                            const Pose& pose) {
  const Eigen::Matrix3d r = pose_rotation(pose);
  const Eigen::Vector3d o = fragment.cut.center_mm;
  std::vector<std::array<Eigen::Vector3d, 3>> out(model.surface.size());
  for (std::size_t e = 0; e < out.size(); ++e) {
    const bool moves = fragment.triangle_moves.empty() || fragment.triangle_moves[e];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = model.surface.vertex(e, k);
      out[e][static_cast<std::size_t>(k)] = moves ? Eigen::Vector3d(o + r * (p - o) + pose.translation_mm) : p;
    }
  }
  return out;
}

ReportData load_report_data(const std::filesystem::path& result_h5,
                            const std::optional<std::filesystem::path>& labels_from) {
  ReportData d;
  d.source = result_h5;
  const h5::File f = h5::File::open_read(result_h5);
  const bool is_sweep = f.exists("/sweep/peak_pressure_mpa");
  const bool is_analysis = f.exists("/analysis/pressure_mpa");
  if (!is_sweep && !is_analysis)
    throw InputError(fmt::format("{}: neither a sweep (/sweep) nor an analysis result (/analysis); "
                                 "`coxa report` reads what `coxa sweep` or `coxa analyze` wrote",
                                 result_h5.string()));
  d.kind = is_sweep ? "sweep" : "analysis";
  d.model = read_model(f);
  d.config = config_of(f);
  if (f.exists("/model/labels")) {
    d.labels = read_labels(f);
  } else if (labels_from) {
    const h5::File m = h5::File::open_read(*labels_from);
    if (m.exists("/model/labels"))
      d.labels = read_labels(m);
    else
      d.notes.push_back(fmt::format("{} has no label volume either", labels_from->string()));
  }
  if (!d.labels)
    d.notes.push_back(
        "no bone surfaces: the file holds no segmentation (/model/labels); a model made from "
        "meshes has none, and for a sweep pass the model.h5 it was made from with --model");
  const Cut cut = cut_from_config(d.config.osteotomy, d.model);
  try {
    d.fragment = cut_fragment(d.model, d.labels ? &*d.labels : nullptr, cut);
  } catch (const InputError& e) {
    // A sweep cannot exist without its fragment; a single unmoved pose needs none.
    if (is_sweep) throw;
    d.fragment = Fragment{cut, std::vector<std::uint8_t>(d.model.surface.size(), 0), 0};
    d.notes.push_back(fmt::format("no osteotomy fragment: {}", e.what()));
  }
  const Coverage pre = d.model.coverage.value_or(nan_coverage());

  if (is_sweep) {
    SweepGrid g;
    g.anterior_deg = f.read_f64("/sweep/anterior_deg").data;
    g.lateral_deg = f.read_f64("/sweep/lateral_deg").data;
    g.peak_pressure_mpa = f.read_f64("/sweep/peak_pressure_mpa").data;
    if (f.exists("/sweep/low_pressure_zone")) {
      g.low_pressure_zone = f.read_u8("/sweep/low_pressure_zone").data;
      g.zone_margin_pct = f.attr_double("/sweep/low_pressure_zone", "margin_pct").value_or(kNaN);
    }
    g.low_pressure_zone.resize(g.peak_pressure_mpa.size(), 0);
    g.optimum_found = f.attr_double("/sweep/optimum", "found").value_or(0) != 0 &&
                      f.attr_double("/sweep/optimum", "anterior_deg").has_value();
    if (g.optimum_found) {
      g.optimum_anterior_deg = *f.attr_double("/sweep/optimum", "anterior_deg");
      g.optimum_lateral_deg = *f.attr_double("/sweep/optimum", "lateral_deg");
      g.optimum_peak_pressure_mpa = f.attr_double("/sweep/optimum", "peak_pressure_mpa").value_or(kNaN);
      std::size_t ia = 0, il = 0;
      for (std::size_t i = 0; i < g.anterior_deg.size(); ++i)
        if (std::abs(g.anterior_deg[i] - g.optimum_anterior_deg) < std::abs(g.anterior_deg[ia] - g.optimum_anterior_deg)) ia = i;
      for (std::size_t j = 0; j < g.lateral_deg.size(); ++j)
        if (std::abs(g.lateral_deg[j] - g.optimum_lateral_deg) < std::abs(g.lateral_deg[il] - g.optimum_lateral_deg)) il = j;
      g.optimum_index = ia * g.lateral_deg.size() + il;
    }
    g.has_fields = f.exists("/sweep/pressure_mpa");
    if (g.has_fields) {
      const auto a = f.read_f64("/sweep/pressure_mpa");
      g.fields.assign(a.data.begin(), a.data.end());
    }

    d.before = make_map(d, "before the osteotomy", Pose{});
    recompute(d, d.before);
    // The unmoved pose's coverage by the sweep's own measure (so before and after compare),
    // else the model's pre-operative coverage.
    d.before.coverage = pre;
    for (auto [name, field] : {std::pair{"lce_deg", &Coverage::lce_deg}, std::pair{"ace_deg", &Coverage::ace_deg},
                               std::pair{"head_coverage_pct", &Coverage::head_coverage_pct}}) {
      const double v = f.attr_double("/sweep/baseline", name).value_or(kNaN);
      if (std::isfinite(v)) d.before.coverage.*field = v;
    }
    if (g.optimum_found) {
      Pose p;
      p.anterior_deg = g.optimum_anterior_deg;
      p.lateral_deg = g.optimum_lateral_deg;
      PoseMap m = make_map(d, "at the optimum", p);
      const std::size_t m_tri = d.model.surface.size();
      if (g.has_fields && g.fields.size() == g.peak_pressure_mpa.size() * m_tri) {
        m.pressure_mpa.assign(g.fields.begin() + static_cast<std::ptrdiff_t>(g.optimum_index * m_tri),
                              g.fields.begin() + static_cast<std::ptrdiff_t>((g.optimum_index + 1) * m_tri));
        mark_dropped(d, m);
        m.source = "stored in the file (/sweep/pressure_mpa)";
        m.peak_pressure_mpa = g.optimum_peak_pressure_mpa;
        m.mean_pressure_mpa = grid_value(f, "/sweep/mean_pressure_mpa", g.optimum_index);
        m.contact_area_mm2 = grid_value(f, "/sweep/contact_area_mm2", g.optimum_index);
      } else {
        recompute(d, m);
      }
      m.coverage.lce_deg = grid_value(f, "/sweep/lce_deg", g.optimum_index);
      m.coverage.ace_deg = grid_value(f, "/sweep/ace_deg", g.optimum_index);
      m.coverage.head_coverage_pct = grid_value(f, "/sweep/head_coverage_pct", g.optimum_index);
      d.optimum = std::move(m);
    } else {
      d.notes.push_back("the sweep found no optimum (no pose gave an answer within the constraints)");
    }
    d.sweep = std::move(g);
  } else {
    Pose p;
    if (f.exists("/analysis/anterior_deg")) p.anterior_deg = f.read_scalar_f64("/analysis/anterior_deg");
    if (f.exists("/analysis/lateral_deg")) p.lateral_deg = f.read_scalar_f64("/analysis/lateral_deg");
    const bool moved = p.anterior_deg != 0 || p.lateral_deg != 0;
    d.before = make_map(d, moved ? fmt::format("at anterior {:g} deg, lateral {:g} deg", p.anterior_deg,
                                               p.lateral_deg)
                                 : "before the osteotomy",
                        p);
    d.before.pressure_mpa = f.read_f64("/analysis/pressure_mpa").data;
    if (moved) mark_dropped(d, d.before);
    d.before.status = static_cast<SolveStatus>(f.read_i32("/analysis/status").data.at(0));
    d.before.peak_pressure_mpa = f.read_scalar_f64("/analysis/peak_pressure_mpa");
    d.before.mean_pressure_mpa = f.read_scalar_f64("/analysis/mean_pressure_mpa");
    d.before.contact_area_mm2 = f.read_scalar_f64("/analysis/contact_area_mm2");
    d.before.coverage = moved ? nan_coverage() : pre;
    d.before.source = "stored in the file (/analysis/pressure_mpa)";
    d.notes.push_back("a single-pose result: no sweep heat map and no optimum (run `coxa sweep` for those)");
  }
  return d;
}

}  // namespace coxa::report
