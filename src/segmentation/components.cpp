// 6-connected components on runs: a bone mask of tens of millions of voxels is a few hundred
// thousand runs along the rows, so union-find over runs is far cheaper than over voxels.
#include <cstring>
#include <limits>
#include <numeric>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

// The first index from i on whose voxel is not (set ? non-zero : zero), 8 voxels at a time over
// long stretches (bone is sparse, background runs are long).
std::int64_t skip_while(const std::uint8_t* row, std::int64_t i, std::int64_t n, bool set) {
  for (; i + 8 <= n; i += 8) {
    std::uint64_t word;
    std::memcpy(&word, row + i, 8);
    // All eight zero, or (for set) all eight non-zero.
    const bool uniform =
        set ? ((word - 0x0101010101010101ull) & ~word & 0x8080808080808080ull) == 0 : word == 0;
    if (!uniform) break;
  }
  while (i < n && ((row[i] != 0) == set)) ++i;
  return i;
}

}  // namespace

Runs extract_runs(const std::vector<std::uint8_t>& mask, const Grid& grid, bool foreground,
                  int threads) {
  const std::int64_t n0 = grid.n[0], rows = grid.rows();
  const std::int64_t chunks = chunk_count(rows);
  // Each chunk of rows collects its runs on its own; concatenating in chunk order gives the
  // same runs for any thread count.
  std::vector<std::vector<std::int32_t>> begins(static_cast<std::size_t>(chunks));
  std::vector<std::vector<std::int32_t>> ends(static_cast<std::size_t>(chunks));
  Runs runs;
  runs.row_begin.assign(static_cast<std::size_t>(rows) + 1, 0);
  for_chunks(rows, threads, [&](std::int64_t c, std::int64_t r0, std::int64_t r1) {
    auto& b = begins[static_cast<std::size_t>(c)];
    auto& e = ends[static_cast<std::size_t>(c)];
    for (std::int64_t r = r0; r < r1; ++r) {
      const std::uint8_t* row = mask.data() + r * n0;
      std::uint32_t in_row = 0;
      std::int64_t i = 0;
      while (i < n0) {
        i = skip_while(row, i, n0, !foreground);
        if (i == n0) break;
        const std::int64_t start = i;
        i = skip_while(row, i, n0, foreground);
        b.push_back(static_cast<std::int32_t>(start));
        e.push_back(static_cast<std::int32_t>(i));
        ++in_row;
      }
      runs.row_begin[static_cast<std::size_t>(r) + 1] = in_row;
    }
  });
  for (std::int64_t r = 0; r < rows; ++r)
    runs.row_begin[static_cast<std::size_t>(r) + 1] += runs.row_begin[static_cast<std::size_t>(r)];
  runs.begin.reserve(runs.row_begin.back());
  runs.end.reserve(runs.row_begin.back());
  for (std::int64_t c = 0; c < chunks; ++c) {
    const auto& b = begins[static_cast<std::size_t>(c)];
    const auto& e = ends[static_cast<std::size_t>(c)];
    runs.begin.insert(runs.begin.end(), b.begin(), b.end());
    runs.end.insert(runs.end.end(), e.begin(), e.end());
  }
  return runs;
}

Labelling connect_runs(const Runs& runs, const Grid& grid) {
  const std::size_t m = runs.size();
  std::vector<std::uint32_t> parent(m);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  // The smaller run index stays the root, so each component's root is its first run.
  auto unite = [&](std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a < b)
      parent[b] = a;
    else if (b < a)
      parent[a] = b;
  };
  const auto& rb = runs.row_begin;
  auto merge_rows = [&](std::int64_t r, std::int64_t q) {
    std::uint32_t a = rb[static_cast<std::size_t>(r)], ae = rb[static_cast<std::size_t>(r) + 1];
    std::uint32_t b = rb[static_cast<std::size_t>(q)], be = rb[static_cast<std::size_t>(q) + 1];
    while (a < ae && b < be) {
      if (runs.begin[a] < runs.end[b] && runs.begin[b] < runs.end[a]) unite(a, b);
      if (runs.end[a] < runs.end[b])
        ++a;
      else
        ++b;
    }
  };
  const std::int64_t n1 = grid.n[1];
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < n1; ++j) {
      const std::int64_t r = j + n1 * k;
      if (j > 0) merge_rows(r, r - 1);
      if (k > 0) merge_rows(r, r - n1);
    }
  Labelling out;
  out.of_run.resize(m);
  constexpr std::uint32_t unset = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> id(m, unset);
  for (std::uint32_t x = 0; x < m; ++x) {
    const std::uint32_t root = find(x);
    if (id[root] == unset) id[root] = out.count++;
    out.of_run[x] = id[root];
  }
  return out;
}

std::vector<ComponentStats> component_stats(const Runs& runs, const Labelling& labels,
                                            const Grid& grid, const Frame& frame) {
  std::vector<ComponentStats> stats(labels.count);
  std::vector<bool> seen(labels.count, false);
  const Eigen::Vector3d zrow = frame.step.row(2).transpose();
  const std::int64_t n1 = grid.n[1];
  for (std::int64_t r = 0; r < grid.rows(); ++r) {
    const std::int64_t j = r % n1, k = r / n1;
    const double z_row =
        frame.origin.z() + zrow[1] * static_cast<double>(j) + zrow[2] * static_cast<double>(k);
    for (std::uint32_t u = runs.row_begin[static_cast<std::size_t>(r)];
         u < runs.row_begin[static_cast<std::size_t>(r) + 1]; ++u) {
      auto& s = stats[labels.of_run[u]];
      const std::int64_t i0 = runs.begin[u], i1 = runs.end[u] - 1;
      const double za = z_row + zrow[0] * static_cast<double>(i0);
      const double zb = z_row + zrow[0] * static_cast<double>(i1);
      const Index3 a{i0, j, k}, b{i1, j, k};
      if (!seen[labels.of_run[u]]) {
        seen[labels.of_run[u]] = true;
        s.first = a;
        s.last = b;
        s.min_z = std::min(za, zb);
        s.max_z = std::max(za, zb);
      }
      for (int d = 0; d < 3; ++d) {
        s.first[d] = std::min(s.first[d], a[d]);
        s.last[d] = std::max(s.last[d], b[d]);
      }
      s.min_z = std::min({s.min_z, za, zb});
      s.max_z = std::max({s.max_z, za, zb});
      s.voxels += i1 - i0 + 1;
    }
  }
  return stats;
}

void paint_runs(const Runs& runs, const Labelling& labels, const std::vector<std::uint8_t>& value,
                const Grid& grid, std::vector<std::uint8_t>& out, int threads, const Grid* target) {
  const Grid& t = target ? *target : grid;
  const Index3 off{t.lo[0] - grid.lo[0], t.lo[1] - grid.lo[1], t.lo[2] - grid.lo[2]};
  const std::int64_t n1 = grid.n[1];
  for_chunks(t.rows(), threads, [&](std::int64_t, std::int64_t r0, std::int64_t r1) {
    for (std::int64_t tr = r0; tr < r1; ++tr) {
      const std::int64_t tj = tr % t.n[1], tk = tr / t.n[1];
      const std::int64_t r = (tj + off[1]) + n1 * (tk + off[2]);
      std::uint8_t* row = out.data() + tr * t.n[0];
      for (std::uint32_t u = runs.row_begin[static_cast<std::size_t>(r)];
           u < runs.row_begin[static_cast<std::size_t>(r) + 1]; ++u) {
        const std::uint8_t v = value[labels.of_run[u]];
        if (v == 0) continue;
        const std::int64_t i0 = std::max<std::int64_t>(runs.begin[u] - off[0], 0);
        const std::int64_t i1 = std::min<std::int64_t>(runs.end[u] - off[0], t.n[0]);
        if (i0 < i1) std::fill(row + i0, row + i1, v);
      }
    }
  });
}

}  // namespace coxa::seg
