// Finding pelvis and femur in a bone box: as two components of their own, or by splitting the
// component the threshold joins them into; each candidate is accepted only with a femoral head
// (head_check.cpp).
#include <fmt/format.h>

#include <numbers>
#include <spdlog/spdlog.h>

#include "coxa/error.hpp"
#include "geometry/head_fit_ct.hpp"
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr std::uint8_t pelvis = label_pelvis, femur = label_femur;
constexpr double lowest_tolerance_mm = 25;  // femur candidates reach this close to the lowest bone
// A cut across a real joint runs mostly through its joint space (below the threshold, or a dark
// plate where a thick slice fuses the bones): seen at 55-100 % on real and synthetic hips, at
// 15-35 % for spheres placed in bone that holds no joint. Or it only severs bone bridges across
// an open joint space (osteophytes, noise): little area however little of it is open.
constexpr double min_open_fraction = 0.5;
constexpr double max_closed_share = 0.1;  // of the head's hemisphere, for bridges
// The settling rounds refine the Hough sphere; one that wanders farther than this from it
// (toward the socket, across a narrow joint) has lost the head it started from.
constexpr double max_drift_mm = 4.0;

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

// The femoral head is a ball of bone even where an osteopenic head's trabecular bone falls
// below the threshold and its perforated subchondral shell leaves those voids open to the
// joint space (so no cavity filling reaches them): the unlabelled voxels within 1 mm inside
// the head's sphere become femur.
void fill_head(const Context& ctx, const Grid& grid, const SphereCandidate& head,
               std::vector<std::uint8_t>& labels) {
  const Frame frame = ctx.frame(grid);
  const double r2 = (head.radius_mm - 1.0) * (head.radius_mm - 1.0);
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < grid.n[1]; ++j)
      for (std::int64_t i = 0; i < grid.n[0]; ++i) {
        const std::size_t v = grid.index(i, j, k);
        if (labels[v] != 0) continue;
        const Eigen::Vector3d p =
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        if ((p - head.center).squaredNorm() < r2) labels[v] = femur;
      }
}

// The femoral head fitted to the CT's sub-voxel edges through `labels` (on `grid`), as
// prepare_from_ct fits it; the check's sphere where that fit fails.
SphereFit sub_voxel_head(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& labels,
                         const HeadCheck& check) {
  LabelVolume whole;
  whole.geometry = ctx.ct->geometry;
  assign_buffer(whole.data, static_cast<std::size_t>(whole.geometry.voxel_count()));
  const Grid all{{0, 0, 0}, whole.geometry.dims};
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < grid.n[1]; ++j) {
      const auto src = labels.begin() + static_cast<std::ptrdiff_t>(grid.index(0, j, k));
      std::copy(src, src + grid.n[0],
                whole.data.begin() + static_cast<std::ptrdiff_t>(
                                         all.index(grid.lo[0], grid.lo[1] + j, grid.lo[2] + k)));
    }
  try {
    return geometry::fit_femoral_head(whole, geometry::CtProbe(*ctx.ct, whole));
  } catch (const InputError&) {
    SphereFit fallback;
    fallback.center_mm = check.center;
    fallback.radius_mm = check.radius_mm;
    return fallback;
  }
}

// The LPS x sign of the patient's lateral side, from the femur itself where it is decisive: its
// shaft (the component's lowest 15 mm) lies lateral of the bone above it; else the side asked.
double lateral_sign(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& component,
                    const ComponentStats& stats) {
  const Frame frame = ctx.frame(grid);
  double low_x = 0, rest_x = 0;
  std::int64_t low = 0, rest = 0;
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < grid.n[1]; ++j)
      for (std::int64_t i = 0; i < grid.n[0]; ++i) {
        if (!component[grid.index(i, j, k)]) continue;
        const Eigen::Vector3d p =
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        if (p.z() <= stats.min_z + 15.0) {
          low_x += p.x();
          ++low;
        } else {
          rest_x += p.x();
          ++rest;
        }
      }
  const double fallback = ctx.side == Side::right ? -1.0 : 1.0;
  if (low == 0 || rest == 0) return fallback;
  const double dx = low_x / static_cast<double>(low) - rest_x / static_cast<double>(rest);
  return std::abs(dx) >= 8.0 ? (dx > 0 ? 1.0 : -1.0) : fallback;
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
  // 2. The threshold joins them: cut a femur candidate's component across the joint space,
  // the largest first (a component joining pelvis and femur, or both hips, is large; the small
  // ones reaching as low are fragments of the shaft or of the couch).
  std::vector<std::size_t> joined = femurs;
  std::stable_sort(joined.begin(), joined.end(),
                   [&](std::size_t a, std::size_t b) { return stats[a].voxels > stats[b].voxels; });
  // Why the cut failed, for the message: that of the best-ranked (most spherical) head tried.
  std::string first_why;
  const auto remember = [&](const std::string& why) {
    at.why = why;
    if (first_why.empty()) first_why = why;
  };
  for (std::size_t t = 0; t < std::min<std::size_t>(joined.size(), 3); ++t) {
    const std::size_t f = joined[t];
    std::vector<std::uint8_t> value(comps.count, 0);
    value[f] = 1;
    const Grid sub = grid.sub(stats[f].first, stats[f].last, {1, 1, 1});
    std::vector<std::uint8_t> component, filled;
    assign_buffer(component, sub.count());
    paint_runs(runs, comps, value, grid, component, ctx.threads, &sub);
    filled = component;
    fill_cavities(filled, sub, ctx.exterior_faces(sub), 1, ctx.threads);
    const double lateral_x = lateral_sign(ctx, sub, component, stats[f]);
    const auto heads = find_head_candidates(ctx, sub, filled, 4);
    if (heads.empty())
      at.why = fmt::format("no sphere of femoral-head size ({:g}-{:g} mm) in the {}-voxel component",
                           head_radius_min_mm, head_radius_max_mm, stats[f].voxels);
    for (const SphereCandidate& candidate : heads) {
      // The Hough sphere is good to a couple of millimetres; the head fitted to the femur the
      // cut gives is better, so the cut is repeated around it until the two agree (at most
      // four rounds).
      SphereCandidate head = candidate;
      constexpr double settle_mm = 0.5;  // settled: the fit moves less than this
      for (int round = 0; round < 4; ++round) {
        JointCut cut = cut_across_joint(ctx, sub, component, filled, head, lateral_x);
        if (!cut.ok) {
          remember(cut.why);
          break;
        }
        grow_labels(ctx, sub, filled, cut.labels);
        finish_labels(ctx, sub, component, cut.labels);
        fill_head(ctx, sub, head, cut.labels);
        at.head = check_femoral_head(ctx, sub, cut.labels);
        spdlog::debug("segmentation: cut {} of a {}-voxel component around r {:.1f} mm at ({:.1f}, "
                      "{:.1f}, {:.1f}): {}",
                      round + 1, stats[f].voxels, head.radius_mm, head.center.x(), head.center.y(),
                      head.center.z(), at.head.ok ? at.head.summary : at.head.why);
        if (!at.head.ok) {
          remember(fmt::format("the cut across the joint of the sphere at ({:.0f}, {:.0f}, {:.0f}) "
                               "mm, radius {:.1f} mm, gave no femoral head: {}",
                               head.center.x(), head.center.y(), head.center.z(),
                               head.radius_mm, at.head.why));
          break;
        }
        // Where the fit moves to: the head as prepare_from_ct will fit it, on the CT's
        // sub-voxel edges along rays through the cut's femur (the check's fit to voxel centres
        // lies half a voxel inside the surface, and following it would shrink the sphere).
        const SphereFit edges = sub_voxel_head(ctx, sub, cut.labels, at.head);
        const double moved_mm = (edges.center_mm - head.center).norm(),
                     grew_mm = std::abs(edges.radius_mm - head.radius_mm);
        const double closed_mm2 = (1.0 - cut.open_fraction) * cut.cut_area_mm2,
                     hemisphere_mm2 = 2.0 * std::numbers::pi * head.radius_mm * head.radius_mm;
        if (moved_mm <= settle_mm && grew_mm <= settle_mm && cut.open_fraction < min_open_fraction &&
            closed_mm2 > max_closed_share * hemisphere_mm2) {
          remember(fmt::format("the cut around the sphere at ({:.0f}, {:.0f}, {:.0f}) mm, radius "
                               "{:.1f} mm, runs through bone: {:.0f} mm^2 of it ({:.0f} %) show no "
                               "joint space, expected a joint space over at least {:.0f} % of the "
                               "cut or bone bridges of under {:.0f} % of the head's hemisphere",
                               head.center.x(), head.center.y(), head.center.z(), head.radius_mm,
                               closed_mm2, 100 * (1.0 - cut.open_fraction), 100 * min_open_fraction,
                               100 * max_closed_share));
          break;
        }
        if (moved_mm <= settle_mm && grew_mm <= settle_mm) {
          at.ok = true;
          at.grid = sub;
          at.labels = std::move(cut.labels);
          at.method = "graph_cut";
          at.cut_r_out_mm = cut.r_out_mm;
          return at;
        }
        const double drifted_mm = (edges.center_mm - candidate.center).norm(),
                     changed_mm = std::abs(edges.radius_mm - candidate.radius_mm);
        if (moved_mm > 8.0 || grew_mm > 4.0 || drifted_mm > max_drift_mm || changed_mm > max_drift_mm) {
          remember(fmt::format("the femur's rounded surface (radius {:.1f} mm) is not the sphere "
                               "the cut was placed around (radius {:.1f} mm, {:.1f} mm away)",
                               at.head.radius_mm, head.radius_mm, moved_mm));
          break;
        }
        head.center = edges.center_mm;
        head.radius_mm = edges.radius_mm;
        remember("the cut and the femoral head fitted to it did not settle");
      }
    }
  }
  if (!first_why.empty()) at.why = first_why;
  if (at.why.empty()) at.why = "no split into a femur and a pelvis";
  return at;
}

}  // namespace coxa::seg
