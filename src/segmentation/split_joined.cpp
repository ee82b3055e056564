// Splitting pelvis and femur where the threshold joins them across the joint space.
//
// Two things join them: thin bone-bright bridges (noise, osteophytes, a blurred narrow joint
// space at a few spots), which peeling a voxel layer or two off the bone cuts; and a joint
// space narrower than the blur, which is above the threshold all over the contact but still a
// valley between two cortical shells, which raising the threshold opens. The search tries
// thresholds from the given one upwards and, at each, erosions from shallow to deep, until the
// component falls apart into a femur part (reaching the inferior border) and a pelvis part
// (reaching higher); each such split is handed to the caller to check for a femoral head.
// Both parts then grow back over the whole component at once, brightest voxels first, so the
// border between them runs along the darkest part of whatever joined them.
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr std::uint8_t pelvis = 1, femur = 2;

std::int64_t count_set(const std::vector<std::uint8_t>& mask) {
  std::int64_t n = 0;
  for (auto v : mask) n += v != 0;
  return n;
}

struct Pair {
  std::size_t femur = 0, pelvis = 0;
};

// Femur part: a sizeable piece reaching the component's bottom, the lowest-topped first (the
// ischium can reach the inferior border too, but it belongs to the piece reaching highest);
// pelvis part: the largest other sizeable piece reaching above the femur part's top.
std::vector<Pair> pick_pairs(const std::vector<ComponentStats>& stats, std::int64_t total,
                             double bottom_z, double bottom_tolerance_mm) {
  const std::int64_t floor = std::max<std::int64_t>(200, total / 50);
  std::vector<std::size_t> femurs;
  for (std::size_t c = 0; c < stats.size(); ++c)
    if (stats[c].voxels >= floor && stats[c].min_z <= bottom_z + bottom_tolerance_mm)
      femurs.push_back(c);
  std::stable_sort(femurs.begin(), femurs.end(),
                   [&](std::size_t a, std::size_t b) { return stats[a].max_z < stats[b].max_z; });
  std::vector<Pair> pairs;
  for (auto f : femurs) {
    int best = -1;
    for (std::size_t c = 0; c < stats.size(); ++c) {
      if (c == f || stats[c].voxels < floor || stats[c].max_z <= stats[f].max_z + 1.0) continue;
      if (best < 0 || stats[c].voxels > stats[static_cast<std::size_t>(best)].voxels)
        best = static_cast<int>(c);
    }
    if (best >= 0) pairs.push_back({f, static_cast<std::size_t>(best)});
  }
  return pairs;
}

// The search order: threshold raise (HU) and erosion depth (voxels; odd steps erode by the
// 6-neighbour cross, even ones by the 26-neighbour cube, which approximates a ball), mildest
// first. Noise bridges go at a depth of one or two; a joint space fused by the blur needs the
// threshold raised towards the cortex; deep erosions, which also cut thin pelvis, come last.
struct Level {
  double raise_hu;
  int depth;
};
constexpr Level schedule[] = {
    {0, 1},   {0, 2},    // bridges
    {150, 0}, {150, 1},  // fused joint space
    {300, 0}, {300, 1}, {300, 2}, {450, 0}, {450, 1}, {450, 2}, {600, 0},
    {600, 1}, {600, 2}, {800, 0}, {800, 1}, {0, 3},   {0, 4},   {0, 6},  // thick bridges
    {300, 3}, {300, 4},
};

// level = domain voxels of HU >= t, read straight from the CT row by row.
void raised_level(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& domain,
                  double t, std::vector<std::uint8_t>& level) {
  const auto thr = static_cast<std::int32_t>(std::clamp(std::ceil(t), -40000.0, 40000.0));
  for_chunks(grid.rows(), ctx.threads, [&](std::int64_t, std::int64_t r0, std::int64_t r1) {
    for (std::int64_t r = r0; r < r1; ++r) {
      const std::int64_t j = r % grid.n[1], k = r / grid.n[1];
      const std::int16_t* hu = &ctx.ct->at(grid.lo[0], grid.lo[1] + j, grid.lo[2] + k);
      const std::uint8_t* d = domain.data() + r * grid.n[0];
      std::uint8_t* out = level.data() + r * grid.n[0];
      for (std::int64_t i = 0; i < grid.n[0]; ++i) out[i] = (d[i] != 0) & (hu[i] >= thr);
    }
  });
}

}  // namespace

SplitOutcome split_joined(const Context& ctx, const Grid& grid,
                          const std::vector<std::uint8_t>& component,
                          const SplitValidator& validate) {
  SplitOutcome outcome;
  const auto t0 = std::chrono::steady_clock::now();
  const Faces faces = ctx.exterior_faces(grid);
  const Frame frame = ctx.frame(grid);
  // The domain: the component with its marrow and pores, so a hollow shaft does not erode away.
  std::vector<std::uint8_t> domain;
  assign_buffer(domain, grid.count());
  std::copy(component.begin(), component.end(), domain.begin());
  fill_cavities(domain, grid, faces, 1, ctx.threads);
  const std::int64_t domain_voxels = count_set(domain);
  double bottom_z = 0;
  {
    const Runs runs = extract_runs(domain, grid, true, ctx.threads);
    const Labelling labels = connect_runs(runs, grid);
    const auto stats = component_stats(runs, labels, grid, frame);
    bottom_z = stats.empty() ? 0 : stats[0].min_z;
    for (const auto& s : stats) bottom_z = std::min(bottom_z, s.min_z);
  }
  const Faces no_faces{};
  int tries = 0;
  constexpr int max_tries = 6;  // splits handed to `validate`: each costs a regrowth
  std::vector<std::uint8_t> level, seeds, scratch, labels;
  for (auto* buffer : {&level, &seeds, &scratch, &labels}) assign_buffer(*buffer, grid.count());
  double level_raise = -1;
  int seeds_depth = 0;
  bool level_usable = false;
  for (const Level& step : schedule) {
    if (step.raise_hu != level_raise) {
      level_raise = step.raise_hu;
      if (step.raise_hu == 0) {
        std::copy(domain.begin(), domain.end(), level.begin());
      } else {
        raised_level(ctx, grid, domain, ctx.threshold_hu + step.raise_hu, level);
        // The raised threshold hollows the trabecular interiors: refill them unless they open
        // onto the real background (the joint space does, at the acetabular rim).
        fill_cavities(level, grid, no_faces, 1, ctx.threads, &domain);
      }
      // Past the cortex little is left: no split at this threshold means nothing.
      level_usable = count_set(level) >= domain_voxels / 5;
      std::copy(level.begin(), level.end(), seeds.begin());
      seeds_depth = 0;
    }
    if (!level_usable) continue;
    ++outcome.erosion_steps;
    outcome.highest_threshold_hu =
        std::max(outcome.highest_threshold_hu, ctx.threshold_hu + step.raise_hu);
    for (; seeds_depth < step.depth; ++seeds_depth)
      erode(seeds, grid, /*cube=*/seeds_depth % 2 == 1, ctx.threads, scratch);
    const std::int64_t seed_voxels = count_set(seeds);
    if (seed_voxels < domain_voxels / 10) continue;
    const Runs runs = extract_runs(seeds, grid, true, ctx.threads);
    const Labelling pieces = connect_runs(runs, grid);
    const auto stats = component_stats(runs, pieces, grid, frame);
    if (spdlog::should_log(spdlog::level::trace)) {
      std::vector<std::int64_t> sizes;
      for (const auto& st : stats) sizes.push_back(st.voxels);
      std::sort(sizes.rbegin(), sizes.rend());
      if (sizes.size() > 4) sizes.resize(4);
      spdlog::trace("split: +{} HU, depth {}: {} seed voxels in {} pieces (largest {}) at {:.2f} s",
                    step.raise_hu, step.depth, seed_voxels, pieces.count, fmt::join(sizes, ", "),
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    if (pieces.count < 2) continue;
    const auto pairs =
        pick_pairs(stats, seed_voxels, bottom_z, 10.0 + step.depth * ctx.spacing.maxCoeff());
    for (std::size_t p = 0; p < std::min<std::size_t>(pairs.size(), 2); ++p) {
      std::vector<std::uint8_t> value(pieces.count, 0);
      value[pairs[p].femur] = femur;
      value[pairs[p].pelvis] = pelvis;
      std::fill(labels.begin(), labels.end(), 0);
      paint_runs(runs, pieces, value, grid, labels, ctx.threads);
      grow_labels(ctx, grid, domain, labels);
      if (validate(grid, labels)) {
        outcome.accepted = true;
        outcome.labels = std::move(labels);
        return outcome;
      }
      if (++tries >= max_tries) return outcome;
    }
  }
  return outcome;
}

}  // namespace coxa::seg
