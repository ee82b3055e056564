// Cavity filling: the marrow of the femoral shaft (about 30 HU) and low-density trabecular
// spots fall below the bone threshold but belong to the bone. They are the background
// components that do not reach the outside of the box.
#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

std::int64_t fill_cavities(std::vector<std::uint8_t>& mask, const Grid& grid, const Faces& exterior,
                           std::uint8_t value, int threads,
                           const std::vector<std::uint8_t>* within) {
  const Runs runs = extract_runs(mask, grid, /*foreground=*/false, threads);
  const Labelling labels = connect_runs(runs, grid);
  std::vector<std::uint8_t> is_outside(labels.count, 0);
  const std::int64_t n0 = grid.n[0], n1 = grid.n[1], n2 = grid.n[2];
  for (std::int64_t r = 0; r < grid.rows(); ++r) {
    const std::int64_t j = r % n1, k = r / n1;
    const bool row_on_face = (exterior[1][0] && j == 0) || (exterior[1][1] && j == n1 - 1) ||
                             (exterior[2][0] && k == 0) || (exterior[2][1] && k == n2 - 1);
    for (std::uint32_t u = runs.row_begin[static_cast<std::size_t>(r)];
         u < runs.row_begin[static_cast<std::size_t>(r) + 1]; ++u) {
      std::uint8_t& out = is_outside[labels.of_run[u]];
      if (out) continue;
      if (row_on_face || (exterior[0][0] && runs.begin[u] == 0) ||
          (exterior[0][1] && runs.end[u] == n0)) {
        out = 1;
      } else if (within) {
        const std::uint8_t* w = within->data() + r * n0;
        for (std::int32_t i = runs.begin[u]; i < runs.end[u] && !out; ++i) out = w[i] == 0;
      }
    }
  }
  std::vector<std::uint8_t> paint(labels.count, 0);
  std::int64_t filled = 0;
  for (std::uint32_t u = 0; u < runs.size(); ++u)
    if (!is_outside[labels.of_run[u]]) {
      paint[labels.of_run[u]] = value;
      filled += runs.end[u] - runs.begin[u];
    }
  if (filled > 0) paint_runs(runs, labels, paint, grid, mask, threads);
  return filled;
}

}  // namespace coxa::seg
