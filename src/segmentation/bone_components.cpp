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

double sample_hu(const HuVolume& ct, const Eigen::Vector3d& ijk) {
  const auto& d = ct.geometry.dims;
  const double fi = std::floor(ijk.x()), fj = std::floor(ijk.y()), fk = std::floor(ijk.z());
  const auto i0 = static_cast<std::int64_t>(fi), j0 = static_cast<std::int64_t>(fj),
             k0 = static_cast<std::int64_t>(fk);
  const double u = ijk.x() - fi, v = ijk.y() - fj, w = ijk.z() - fk;
  double sum = 0;
  for (int c = 0; c < 8; ++c) {
    const std::int64_t i = i0 + (c & 1), j = j0 + ((c >> 1) & 1), k = k0 + ((c >> 2) & 1);
    const double weight = ((c & 1) ? u : 1 - u) * ((c & 2) ? v : 1 - v) * ((c & 4) ? w : 1 - w);
    if (weight == 0) continue;
    const double hu = (i < 0 || j < 0 || k < 0 || i >= d[0] || j >= d[1] || k >= d[2])
                          ? -1000.0
                          : static_cast<double>(ct.at(i, j, k));
    sum += weight * hu;
  }
  return sum;
}

}  // namespace coxa::seg
