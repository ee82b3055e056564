// segment_hip: threshold, keep the analysed side, connected components, then find the femur
// (reaching the inferior border, with a rounded head) and the pelvis (reaching higher) either
// as two components or, where the threshold joins them, by splitting the joined component.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <numeric>

#include "coxa/error.hpp"
#include "coxa/segmentation.hpp"
#include "segmentation/segmentation_detail.hpp"

namespace coxa {

namespace {

using namespace seg;

constexpr std::uint8_t pelvis = label_pelvis, femur = label_femur;
constexpr double midline_margin_mm = 20;  // the pelvis crosses the midline; the hip lies far off
constexpr double lowest_tolerance_mm = 10;  // femur candidates reach this close to the lowest bone

void check_input(const HuVolume& ct, const SegmentationOptions& options) {
  const auto& g = ct.geometry;
  if (g.dims[0] < 2 || g.dims[1] < 2 || g.dims[2] < 2)
    throw InputError(fmt::format("the CT volume has {} x {} x {} voxels; expected a 3-D scan",
                                 g.dims[0], g.dims[1], g.dims[2]));
  if (ct.data.size() != static_cast<std::size_t>(g.voxel_count()))
    throw InputError(fmt::format("the CT volume holds {} values for {} voxels", ct.data.size(),
                                 g.voxel_count()));
  if (!g.spacing_mm.allFinite() || g.spacing_mm.minCoeff() <= 0)
    throw InputError("the CT voxel spacing must be positive");
  if (!g.direction.allFinite() || std::abs(g.direction.determinant()) < 1e-6)
    throw InputError("the CT direction matrix is singular");
  if (!std::isfinite(options.bone_threshold_hu))
    throw InputError("segmentation.bone_threshold_hu must be a finite number");
}

int craniocaudal_axis(const Eigen::Matrix3d& direction) {
  int best = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(direction(2, a)) > std::abs(direction(2, best))) best = a;
  return best;
}

// One labelling of a bone box.
struct Attempt {
  bool ok = false;
  std::string why;
  Grid grid;
  std::vector<std::uint8_t> labels;  // 0 / pelvis / femur on grid
  HeadCheck head;
  std::vector<std::int64_t> sizes;   // the large components, largest first
  bool by_erosion = false;
  int erosion_steps = 0;
};

// Labels only bone, plus each label's own cavities (not those the two enclose together, such as
// a joint space closed off at the rim).
void finish_labels(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& bone,
                   std::vector<std::uint8_t>& labels) {
  for (std::size_t v = 0; v < labels.size(); ++v)
    if (!bone[v]) labels[v] = 0;
  const Faces faces = ctx.exterior_faces(grid);
  std::vector<std::uint8_t> own(grid.count());
  for (std::uint8_t label : {femur, pelvis}) {
    for (std::size_t v = 0; v < own.size(); ++v) own[v] = labels[v] == label;
    fill_cavities(own, grid, faces, 1, ctx.threads);
    for (std::size_t v = 0; v < own.size(); ++v)
      if (own[v] && labels[v] == 0) labels[v] = label;
  }
}

Attempt label_box(const Context& ctx, const BoneBox& box) {
  Attempt at;
  if (box.voxels == 0) {
    at.why = "no bone";
    return at;
  }
  const Grid& grid = box.grid;
  const Runs runs = extract_runs(box.mask, grid, true, ctx.threads);
  const Labelling comps = connect_runs(runs, grid);
  const auto stats = component_stats(runs, comps, grid, ctx.frame(grid));
  // Fragments (calcifications, loose bodies, bone cut by the field of view) do not count.
  const std::int64_t floor = std::max<std::int64_t>(500, box.voxels / 200);
  std::vector<std::size_t> large;
  for (std::size_t c = 0; c < stats.size(); ++c)
    if (stats[c].voxels >= floor) large.push_back(c);
  std::stable_sort(large.begin(), large.end(),
                   [&](std::size_t a, std::size_t b) { return stats[a].voxels > stats[b].voxels; });
  for (auto c : large) at.sizes.push_back(stats[c].voxels);
  if (large.empty()) {
    at.why = "no sizeable bone component";
    return at;
  }
  // Femur candidates: the large components reaching (nearly) lowest, the lowest-topped first
  // (the ischium may reach as low as the femur, but its component reaches higher).
  double lowest = stats[large[0]].min_z;
  for (auto c : large) lowest = std::min(lowest, stats[c].min_z);
  std::vector<std::size_t> femurs;
  for (auto c : large)
    if (stats[c].min_z <= lowest + lowest_tolerance_mm) femurs.push_back(c);
  std::stable_sort(femurs.begin(), femurs.end(),
                   [&](std::size_t a, std::size_t b) { return stats[a].max_z < stats[b].max_z; });
  if (femurs.size() > 3) femurs.resize(3);

  // 1. Pelvis and femur are components of their own.
  std::vector<std::uint8_t> labels;
  for (auto f : femurs) {
    int tried = 0;
    for (auto p : large) {
      if (p == f || stats[p].max_z <= stats[f].max_z + 1.0) continue;
      if (++tried > 2) break;
      std::vector<std::uint8_t> value(comps.count, 0);
      value[f] = femur;
      value[p] = pelvis;
      labels.assign(grid.count(), 0);
      paint_runs(runs, comps, value, grid, labels, ctx.threads);
      finish_labels(ctx, grid, box.mask, labels);
      at.head = check_femoral_head(ctx, grid, labels);
      spdlog::debug("segmentation: components {} (femur) and {} (pelvis): {}", stats[f].voxels,
                    stats[p].voxels, at.head.ok ? "femoral head found" : at.head.why);
      if (at.head.ok) {
        at.ok = true;
        at.grid = grid;
        at.labels = std::move(labels);
        return at;
      }
      at.why = at.head.why;
    }
  }
  labels = {};
  // 2. The threshold joins them: split a femur candidate's component.
  for (std::size_t t = 0; t < std::min<std::size_t>(femurs.size(), 2); ++t) {
    const std::size_t f = femurs[t];
    std::vector<std::uint8_t> value(comps.count, 0);
    value[f] = 1;
    const Grid sub = grid.sub(stats[f].first, stats[f].last, {1, 1, 1});
    std::vector<std::uint8_t> component(sub.count(), 0);
    paint_runs(runs, comps, value, grid, component, ctx.threads, &sub);
    const auto validate = [&](const Grid& g, std::vector<std::uint8_t>& split) {
      finish_labels(ctx, g, component, split);
      at.head = check_femoral_head(ctx, g, split);
      spdlog::debug("segmentation: split of a {}-voxel component: {}", stats[f].voxels,
                    at.head.ok ? "femoral head found" : at.head.why);
      if (!at.head.ok) at.why = at.head.why;
      return at.head.ok;
    };
    SplitOutcome split = split_joined(ctx, sub, component, validate);
    if (split.accepted) {
      at.ok = true;
      at.grid = sub;
      at.labels = std::move(split.labels);
      at.by_erosion = true;
      at.erosion_steps = split.erosion_steps;
      return at;
    }
  }
  if (at.why.empty()) at.why = "no split into a femur and a pelvis";
  return at;
}

std::string describe_components(const std::vector<std::int64_t>& sizes, Side side) {
  if (sizes.empty()) return fmt::format("found no bone component on the {} side", to_string(side));
  std::string list;
  const std::size_t shown = std::min<std::size_t>(sizes.size(), 5);
  for (std::size_t i = 0; i < shown; ++i) {
    if (i > 0) list += i + 1 == shown && shown == sizes.size() ? " and " : ", ";
    list += std::to_string(sizes[i]);
  }
  if (shown < sizes.size()) list += ", ...";
  return fmt::format("found {} bone component{} on the {} side ({} voxels)", sizes.size(),
                     sizes.size() == 1 ? "" : "s", to_string(side), list);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

[[noreturn]] void throw_not_found(const Attempt& at, Side side) {
  throw InputError(fmt::format(
      "{}; expected a pelvis and a femur ({}; does the field of view hold the {} hip joint, "
      "femoral head and all?)",
      describe_components(at.sizes, side), at.why, to_string(side)));
}

// Which hip the labelled femur is: its head lies medial of its shaft (towards +x for a right
// hip, whose side is the patient's right, -x); failing that, which side of the midline it is.
std::optional<Side> side_of(const HeadCheck& head, const std::optional<double>& midline) {
  constexpr double decisive_offset_mm = 8;
  const double dx = head.center.x() - head.shaft_x;
  if (std::abs(dx) >= decisive_offset_mm) return dx > 0 ? Side::right : Side::left;
  if (midline && std::abs(head.center.x() - *midline) >= decisive_offset_mm)
    return head.center.x() < *midline ? Side::right : Side::left;
  return std::nullopt;
}

}  // namespace

LabelVolume segment_hip(const HuVolume& ct, const SegmentationOptions& options,
                        SegmentationReport* report) {
  check_input(ct, options);
  Context ctx;
  ctx.ct = &ct;
  ctx.threads = sweep::resolve_threads(options.threads);
  ctx.cc_axis = craniocaudal_axis(ct.geometry.direction);
  ctx.threshold_hu = options.bone_threshold_hu;
  ctx.spacing = ct.geometry.spacing_mm;
  const Side side = options.side;

  const auto t0 = std::chrono::steady_clock::now();
  const VolumeScan scan = scan_volume(ctx);
  spdlog::debug("segmentation: scanned {} voxels in {:.2f} s: {} bone", ct.data.size(),
                seconds_since(t0), scan.bone_voxels);
  const std::string check_hint =
      "expected a CT of the hip (is it a CT? check segmentation.bone_threshold_hu)";
  if (scan.bone_voxels == 0)
    throw InputError(fmt::format("the volume holds no bone above {:g} HU; {}",
                                 options.bone_threshold_hu, check_hint));
  if (scan.bone_voxels < 1000)
    throw InputError(fmt::format("the volume holds only {} voxels of bone above {:g} HU; {}",
                                 scan.bone_voxels, options.bone_threshold_hu, check_hint));

  // Both hips in view: keep the requested side of the midline (with a margin) and label there.
  const std::optional<double> midline = estimate_midline(scan);
  const double sign = side == Side::right ? 1.0 : -1.0;  // right = -x: keep x < cut
  std::optional<Attempt> cut_attempt;
  Attempt result;
  if (midline) {
    const SideCut cut{*midline + sign * midline_margin_mm, sign};
    const BoneBox box = extract_bone_box(ctx, scan, cut);
    spdlog::debug("segmentation: {} bone voxels on the {} side ({:.2f} s)", box.voxels,
                  to_string(side), seconds_since(t0));
    Attempt at = label_box(ctx, box);
    // A femur touching the cut means the midline estimate went through the hip.
    const double extreme = sign > 0 ? at.head.femur_max_x : at.head.femur_min_x;
    if (at.ok && sign * (cut.x_cut - extreme) > 2.0) result = std::move(at);
    else cut_attempt = std::move(at);
    spdlog::debug("segmentation: midline at x = {:.1f} mm; {} side {}", *midline,
                  to_string(side), result.ok ? "labelled" : "not labelled");
  }
  if (!result.ok) {
    // One hip in view (or the cut failed): label the whole volume, then check the side.
    const BoneBox box = extract_bone_box(ctx, scan, std::nullopt);
    spdlog::debug("segmentation: {} bone voxels in the {} x {} x {} bone box ({:.2f} s)",
                  box.voxels, box.grid.n[0], box.grid.n[1], box.grid.n[2], seconds_since(t0));
    Attempt at = label_box(ctx, box);
    if (!at.ok) throw_not_found(cut_attempt ? *cut_attempt : at, side);
    const std::optional<Side> found = side_of(at.head, midline);
    if (found && *found != side)
      throw InputError(fmt::format(
          "the volume holds a {} hip (its femoral head lies {:.0f} mm to the patient's {} of its "
          "shaft), not the {} hip that was asked for; check the side",
          to_string(*found), std::abs(at.head.center.x() - at.head.shaft_x),
          at.head.center.x() > at.head.shaft_x ? "left" : "right", to_string(side)));
    result = std::move(at);
  }

  LabelVolume out;
  out.geometry = ct.geometry;
  out.data.assign(static_cast<std::size_t>(ct.geometry.voxel_count()), 0);
  const Grid& g = result.grid;
  const Grid whole{{0, 0, 0}, ct.geometry.dims};
  for_chunks(g.n[2], ctx.threads, [&](std::int64_t, std::int64_t a, std::int64_t b) {
    for (std::int64_t k = a; k < b; ++k)
      for (std::int64_t j = 0; j < g.n[1]; ++j) {
        const auto src = result.labels.begin() + static_cast<std::ptrdiff_t>(g.index(0, j, k));
        std::copy(src, src + g.n[0],
                  out.data.begin() + static_cast<std::ptrdiff_t>(
                                         whole.index(g.lo[0], g.lo[1] + j, g.lo[2] + k)));
      }
  });
  if (report) {
    report->bone_voxels = scan.bone_voxels;
    report->components = static_cast<int>(result.sizes.size());
    report->separated_by_erosion = result.by_erosion;
    report->erosion_steps = result.erosion_steps;
    report->pelvis_voxels = std::count(result.labels.begin(), result.labels.end(), pelvis);
    report->femur_voxels = std::count(result.labels.begin(), result.labels.end(), femur);
  }
  spdlog::debug(
      "segmentation: femoral head r = {:.1f} mm at ({:.1f}, {:.1f}, {:.1f}) LPS; {:.2f} s in all",
      result.head.radius_mm, result.head.center.x(), result.head.center.y(),
      result.head.center.z(), seconds_since(t0));
  return out;
}

}  // namespace coxa
