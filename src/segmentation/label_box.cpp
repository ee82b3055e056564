// Finding pelvis and femur in a bone box: as two components of their own, or by splitting the
// component the threshold joins them into; each candidate is accepted only with a femoral head
// (head_check.cpp).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr std::uint8_t pelvis = label_pelvis, femur = label_femur;
constexpr double lowest_tolerance_mm = 25;  // femur candidates reach this close to the lowest bone

// Labels only bone, plus each label's own cavities (not those the two enclose together, such as
// a joint space closed off at the rim).
void finish_labels(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& bone,
                   std::vector<std::uint8_t>& labels) {
  for (std::size_t v = 0; v < labels.size(); ++v)
    if (!bone[v]) labels[v] = 0;
  const Faces faces = ctx.exterior_faces(grid);
  std::vector<std::uint8_t> own;
  assign_buffer(own, grid.count());
  for (std::uint8_t label : {femur, pelvis}) {
    for (std::size_t v = 0; v < own.size(); ++v) own[v] = labels[v] == label;
    fill_cavities(own, grid, faces, 1, ctx.threads);
    for (std::size_t v = 0; v < own.size(); ++v)
      if (own[v] && labels[v] == 0) labels[v] = label;
  }
}

}  // namespace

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
      if (++tried > 3) break;  // the CT table or the sacrum may outrank the pelvis in size
      std::vector<std::uint8_t> value(comps.count, 0);
      value[f] = femur;
      value[p] = pelvis;
      assign_buffer(labels, grid.count());
      paint_runs(runs, comps, value, grid, labels, ctx.threads);
      finish_labels(ctx, grid, box.mask, labels);
      at.head = check_femoral_head(ctx, grid, labels);
      spdlog::debug("segmentation: components {} (femur) and {} (pelvis): {}", stats[f].voxels,
                    stats[p].voxels, at.head.ok ? at.head.summary : at.head.why);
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
    std::vector<std::uint8_t> component;
    assign_buffer(component, sub.count());
    paint_runs(runs, comps, value, grid, component, ctx.threads, &sub);
    const auto validate = [&](const Grid& g, std::vector<std::uint8_t>& split) {
      finish_labels(ctx, g, component, split);
      at.head = check_femoral_head(ctx, g, split);
      spdlog::debug("segmentation: split of a {}-voxel component: {}", stats[f].voxels,
                    at.head.ok ? at.head.summary : at.head.why);
      if (!at.head.ok) at.why = at.head.why;
      return at.head.ok;
    };
    SplitOutcome split = split_joined(ctx, sub, component, validate);
    if (!split.accepted && split.erosion_steps > 0)
      at.why = fmt::format(
          "no threshold up to {:g} HU and no erosion split the {}-voxel component into a femur "
          "with a rounded head and a pelvis reaching higher{}{}",
          split.highest_threshold_hu, stats[f].voxels,
          at.why.empty() ? "" : "; last try: ", at.why);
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

}  // namespace coxa::seg
