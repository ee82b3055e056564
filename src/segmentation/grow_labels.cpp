// Marker watershed on the HU by a bucket queue: 32 HU per bucket, processed from the brightest
// down, first in first out within a bucket, so the result depends on the data only.
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

void grow_labels(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& domain,
                 std::vector<std::uint8_t>& labels) {
  constexpr int buckets = 128, shift = 5;  // HU -1024 .. 3071
  const auto bucket_of = [](std::int16_t hu) {
    return std::clamp((static_cast<int>(hu) + 1024) >> shift, 0, buckets - 1);
  };
  const HuVolume& ct = *ctx.ct;
  const std::int64_t n0 = grid.n[0], n1 = grid.n[1], n2 = grid.n[2];
  const std::int64_t s1 = n0, s2 = n0 * n1;
  const std::int64_t c1 = ct.geometry.dims[0], c2 = c1 * ct.geometry.dims[1];
  std::vector<std::vector<std::uint32_t>> queue(buckets);
  std::vector<std::size_t> head(buckets, 0);
  int current = buckets - 1;
  const auto open = [&](std::size_t u) { return domain[u] != 0 && labels[u] == 0; };
  // Seeds with an unlabelled domain neighbour start in the top bucket, in index order.
  for (std::int64_t k = 0; k < n2; ++k)
    for (std::int64_t j = 0; j < n1; ++j)
      for (std::int64_t i = 0; i < n0; ++i) {
        const std::size_t v = grid.index(i, j, k);
        if (labels[v] == 0) continue;
        if ((i > 0 && open(v - 1)) || (i + 1 < n0 && open(v + 1)) || (j > 0 && open(v - s1)) ||
            (j + 1 < n1 && open(v + s1)) || (k > 0 && open(v - s2)) || (k + 1 < n2 && open(v + s2)))
          queue[current].push_back(static_cast<std::uint32_t>(v));
      }
  while (current >= 0) {
    auto& q = queue[static_cast<std::size_t>(current)];
    auto& h = head[static_cast<std::size_t>(current)];
    if (h == q.size()) {
      std::vector<std::uint32_t>().swap(q);
      --current;
      continue;
    }
    const std::size_t v = q[h++];
    const std::int64_t i = static_cast<std::int64_t>(v % static_cast<std::size_t>(n0));
    const std::int64_t rest = static_cast<std::int64_t>(v / static_cast<std::size_t>(n0));
    const std::int64_t j = rest % n1, k = rest / n1;
    const std::int16_t* hu = &ct.at(grid.lo[0] + i, grid.lo[1] + j, grid.lo[2] + k);
    const std::uint8_t label = labels[v];
    // A neighbour brighter than the current level still waits its turn at this level: it is
    // reached through the darker path.
    const auto visit = [&](std::size_t u, std::int64_t ct_step) {
      if (!open(u)) return;
      labels[u] = label;
      queue[static_cast<std::size_t>(std::min(bucket_of(hu[ct_step]), current))].push_back(
          static_cast<std::uint32_t>(u));
    };
    if (i > 0) visit(v - 1, -1);
    if (i + 1 < n0) visit(v + 1, 1);
    if (j > 0) visit(v - s1, -c1);
    if (j + 1 < n1) visit(v + s1, c1);
    if (k > 0) visit(v - s2, -c2);
    if (k + 1 < n2) visit(v + s2, c2);
  }
}

}  // namespace coxa::seg
