// The CT's bone as run-length components, and trilinear HU, for the pelvic landmark search.
#include <cmath>

#include "segmentation/pelvic_landmarks_detail.hpp"

namespace coxa::seg {

BoneComponents label_bone(const Context& ctx) {
  const HuVolume& ct = *ctx.ct;
  BoneComponents bone;
  bone.grid = Grid{{0, 0, 0}, ct.geometry.dims};
  std::vector<std::uint8_t> mask;
  assign_buffer(mask, bone.grid.count());
  const auto thr = static_cast<std::int32_t>(std::ceil(ctx.threshold_hu));
  for_chunks(static_cast<std::int64_t>(mask.size()), ctx.threads,
             [&](std::int64_t, std::int64_t a, std::int64_t b) {
               for (std::int64_t v = a; v < b; ++v)
                 mask[static_cast<std::size_t>(v)] = ct.data[static_cast<std::size_t>(v)] >= thr;
             });
  bone.runs = extract_runs(mask, bone.grid, true, ctx.threads);
  bone.labels = connect_runs(bone.runs, bone.grid);
  bone.stats = component_stats(bone.runs, bone.labels, bone.grid, ctx.frame(bone.grid));
  return bone;
}

std::vector<std::uint8_t> paint_components(const BoneComponents& bone,
                                           const std::vector<std::uint8_t>& keep, int threads) {
  std::vector<std::uint8_t> out;
  assign_buffer(out, bone.grid.count());
  paint_runs(bone.runs, bone.labels, keep, bone.grid, out, threads);
  return out;
}


}  // namespace coxa::seg
