// segment_hip: threshold, keep the analysed side (label_box.cpp finds pelvis and femur in the
// bone that is left), check the side, write the label volume.
//
// Side: with both hips in view (the body's whole width, or bone spanning two hips) the bone on
// the requested side of the midline is labelled. A one-hip field of view (a phantom, a cropped
// reconstruction) says nothing about the midline: all bone is labelled and the femur's own
// shape tells the side (its head lies medial of its shaft).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "coxa/error.hpp"
#include "coxa/segmentation.hpp"
#include "segmentation/segmentation_detail.hpp"

namespace coxa {

namespace {

using namespace seg;

constexpr double midline_margin_mm = 20;  // the pelvis crosses the midline; the hip lies far off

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
  if (g.voxel_count() >= (std::int64_t{1} << 31))
    throw InputError(
        fmt::format("the CT volume has {} voxels; at most 2^31 are supported", g.voxel_count()));
  if (!std::isfinite(options.bone_threshold_hu))
    throw ConfigError("segmentation.bone_threshold_hu must be a finite number");
}

int craniocaudal_axis(const Eigen::Matrix3d& direction) {
  int best = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(direction(2, a)) > std::abs(direction(2, best))) best = a;
  return best;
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
      "{}; expected a pelvis and a femur ({}). Does the field of view hold the {} hip joint, "
      "femoral head and all? A joint space narrower than the slice spacing cannot be split.",
      describe_components(at.sizes, side), at.why, to_string(side)));
}

// Which hip the labelled femur is, and why: its head lies medial of its shaft (towards +x for
// a right hip, whose side is the patient's right, -x); failing that, the side of the midline.
struct SideEvidence {
  Side side;
  std::string why;
};
std::optional<SideEvidence> side_of(const HeadCheck& head, const std::optional<double>& midline) {
  constexpr double decisive_offset_mm = 8;
  const double dx = head.center.x() - head.shaft_x;
  if (std::abs(dx) >= decisive_offset_mm)
    return SideEvidence{dx > 0 ? Side::right : Side::left,
                        fmt::format("its femoral head lies {:.0f} mm to the patient's {} of its "
                                    "shaft",
                                    std::abs(dx), dx > 0 ? "left" : "right")};
  if (midline && std::abs(head.center.x() - *midline) >= decisive_offset_mm)
    return SideEvidence{head.center.x() < *midline ? Side::right : Side::left,
                        fmt::format("its femoral head lies {:.0f} mm to the patient's {} of the "
                                    "body's midline",
                                    std::abs(head.center.x() - *midline),
                                    head.center.x() > *midline ? "left" : "right")};
  return std::nullopt;
}

}  // namespace

LabelVolume segment_hip(const HuVolume& ct, const SegmentationOptions& options,
                        SegmentationReport* report) {
  check_input(ct, options);
  Context ctx;
  ctx.ct = &ct;
  ctx.threads = sweep::resolve_threads(options.threads);
  ctx.side = options.side;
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
    if (at.ok && sign * (cut.x_cut - extreme) > 2.0)
      result = std::move(at);
    else
      cut_attempt = std::move(at);
    spdlog::debug("segmentation: midline at x = {:.1f} mm; {} side {}", *midline, to_string(side),
                  result.ok ? "labelled" : "not labelled");
  }
  if (!result.ok) {
    // One hip in view (or the cut failed): label the whole volume, then check the side.
    const BoneBox box = extract_bone_box(ctx, scan, std::nullopt);
    spdlog::debug("segmentation: {} bone voxels in the {} x {} x {} bone box ({:.2f} s)",
                  box.voxels, box.grid.n[0], box.grid.n[1], box.grid.n[2], seconds_since(t0));
    Attempt at = label_box(ctx, box);
    if (!at.ok) throw_not_found(cut_attempt ? *cut_attempt : at, side);
    const std::optional<SideEvidence> found = side_of(at.head, midline);
    if (found && found->side != side)
      throw InputError(fmt::format(
          "the volume holds a {} hip ({}), not the {} hip that was asked for; check the side",
          to_string(found->side), found->why, to_string(side)));
    result = std::move(at);
  }

  LabelVolume out;
  out.geometry = ct.geometry;
  assign_buffer(out.data, static_cast<std::size_t>(ct.geometry.voxel_count()));
  const Grid& g = result.grid;
  const Grid whole{{0, 0, 0}, ct.geometry.dims};
  for_chunks(g.n[2], ctx.threads, [&](std::int64_t, std::int64_t a, std::int64_t b) {
    for (std::int64_t k = a; k < b; ++k)
      for (std::int64_t j = 0; j < g.n[1]; ++j) {
        const auto src = result.labels.begin() + static_cast<std::ptrdiff_t>(g.index(0, j, k));
        std::copy(src, src + g.n[0],
                  out.data.begin() +
                      static_cast<std::ptrdiff_t>(whole.index(g.lo[0], g.lo[1] + j, g.lo[2] + k)));
      }
  });
  if (report) {
    report->bone_voxels = scan.bone_voxels;
    report->components = static_cast<int>(result.sizes.size());
    report->split_method = result.method;
    report->cut_r_out_mm = result.cut_r_out_mm;
    report->pelvis_voxels = std::count(result.labels.begin(), result.labels.end(), label_pelvis);
    report->femur_voxels = std::count(result.labels.begin(), result.labels.end(), label_femur);
  }
  spdlog::debug(
      "segmentation: femoral head r = {:.1f} mm at ({:.1f}, {:.1f}, {:.1f}) LPS; {:.2f} s in all",
      result.head.radius_mm, result.head.center.x(), result.head.center.y(), result.head.center.z(),
      seconds_since(t0));
  return out;
}

}  // namespace coxa
