// Sphere votes: the Hough transform for spheres (Ballard's generalisation of the circle
// transform) that both femoral-head searches run, the pelvis/femur split (head_hough.cpp) and
// the pelvic landmark search (femoral_head_votes.cpp). Each edge voxel of the CT votes, for
// every radius of a range, for the two points at that distance along its HU gradient: p + r u,
// the centre of a convex surface (bright inside: a femoral head), and p - r u, the centre of a
// concave one (bright outside: an acetabulum). A sphere's edge voxels all vote for its centre;
// a cylinder or a plate spreads its votes along a line or over a sheet. Which edges vote, the
// radii, the cells and how the votes are scored and tested are the callers': the two searches
// ask different questions of the votes, and each keeps its own documented values.
#include <cmath>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

// Central differences, one-sided on the CT's border.
Eigen::Vector3d central_difference_gradient(const HuVolume& ct, const Index3& at) {
  const VolumeGeometry& g = ct.geometry;
  Eigen::Vector3d d_index;
  for (int a = 0; a < 3; ++a) {
    Index3 lo = at, hi = at;
    lo[a] = std::max<std::int64_t>(0, at[a] - 1);
    hi[a] = std::min<std::int64_t>(g.dims[static_cast<std::size_t>(a)] - 1, at[a] + 1);
    const double span = static_cast<double>(hi[a] - lo[a]) * g.spacing_mm[a];
    d_index[a] = span > 0 ? (ct.at(hi[0], hi[1], hi[2]) - ct.at(lo[0], lo[1], lo[2])) / span : 0.0;
  }
  // d_index holds dHU/d(mm along each image axis); the axes are the direction's columns.
  return g.direction * d_index;
}

// Sobel: the difference across the voxel, averaged over the 3 x 3 neighbours around that axis
// (weights 1 2 1), so noise and the slices' steps turn the direction less. `at` must not lie
// on the CT's border.
Eigen::Vector3d sobel_gradient(const HuVolume& ct, const Index3& at) {
  const VolumeGeometry& g = ct.geometry;
  const std::int64_t v = g.index(at[0], at[1], at[2]);
  const std::array<std::int64_t, 3> stride{1, g.dims[0], g.dims[0] * g.dims[1]};
  Eigen::Vector3d grad_index = Eigen::Vector3d::Zero();  // HU per mm along the index axes
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const std::int64_t sa = stride[static_cast<std::size_t>(a)];
    const std::int64_t sb = stride[static_cast<std::size_t>(b)], sc = stride[static_cast<std::size_t>(c)];
    double diff = 0;
    for (int db = -1; db <= 1; ++db)
      for (int dc = -1; dc <= 1; ++dc) {
        const double w = (db == 0 ? 2.0 : 1.0) * (dc == 0 ? 2.0 : 1.0);
        const std::int64_t o = v + db * sb + dc * sc;
        diff += w * (static_cast<double>(ct.data[static_cast<std::size_t>(o + sa)]) -
                     static_cast<double>(ct.data[static_cast<std::size_t>(o - sa)]));
      }
    grad_index[a] = diff / (16.0 * 2.0 * g.spacing_mm[a]);
  }
  return g.direction * grad_index;
}

// One vote for the cell holding p_mm, if any.
void add_vote(const VoteGrid& grid, std::vector<float>& votes, const Eigen::Vector3d& p_mm) {
  const Eigen::Vector3d x = (p_mm - grid.origin_mm) / grid.cell_mm;
  const auto a = static_cast<std::int64_t>(std::floor(x.x())),
             b = static_cast<std::int64_t>(std::floor(x.y())),
             c = static_cast<std::int64_t>(std::floor(x.z()));
  const Index3& n = grid.cells.n;
  if (a < 0 || b < 0 || c < 0 || a >= n[0] || b >= n[1] || c >= n[2]) return;
  votes[grid.cells.index(a, b, c)] += 1.0f;
}

// Whether `at` lies on a face of a box of n voxels (a 6-neighbour of it lies outside the box).
bool on_border(const Index3& at, const Index3& n) {
  for (int a = 0; a < 3; ++a)
    if (at[a] == 0 || at[a] + 1 == n[a]) return true;
  return false;
}

// The HU gradient (HU/mm, LPS) at CT voxel `at`.
Eigen::Vector3d hu_gradient_lps(const HuVolume& ct, const Index3& at, GradientStencil stencil) {
  return stencil == GradientStencil::sobel ? sobel_gradient(ct, at)
                                           : central_difference_gradient(ct, at);
}

}  // namespace

void for_each_edge_point(const HuVolume& ct, const Grid& grid,
                         const std::vector<std::uint8_t>& region, const EdgeSearch& search,
                         const EdgePointFn& fn) {
  const Frame frame = Frame::of(ct.geometry, grid);
  const Index3 stride{1, grid.n[0], grid.n[0] * grid.n[1]};
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < grid.n[1]; ++j)
      for (std::int64_t i = 0; i < grid.n[0]; ++i) {
        const std::size_t v = grid.index(i, j, k);
        if (!region[v]) continue;
        if (search.boundary_only) {
          if (on_border({i, j, k}, grid.n)) continue;
          bool boundary = false;
          for (int a = 0; a < 3 && !boundary; ++a) {
            const auto s = static_cast<std::size_t>(stride[a]);
            boundary = !region[v - s] || !region[v + s];
          }
          if (!boundary) continue;
        }
        const Index3 at{grid.lo[0] + i, grid.lo[1] + j, grid.lo[2] + k};
        if (search.stencil == GradientStencil::sobel && on_border(at, ct.geometry.dims)) continue;
        const Eigen::Vector3d gradient = hu_gradient_lps(ct, at, search.stencil);
        const double norm = gradient.norm();
        if (!(norm >= search.min_gradient_hu_per_mm)) continue;
        fn(frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)),
           gradient / norm);
      }
}

VoteGrid VoteGrid::covering(const Eigen::Vector3d& lo_mm, const Eigen::Vector3d& hi_mm,
                            double cell_mm, int pad_cells) {
  VoteGrid out;
  out.cell_mm = cell_mm;
  out.origin_mm = lo_mm.array() - pad_cells * cell_mm;
  for (int a = 0; a < 3; ++a)
    out.cells.n[a] = std::max<std::int64_t>(
        1, static_cast<std::int64_t>(std::ceil((hi_mm[a] - lo_mm[a]) / cell_mm)) + 1 + 2 * pad_cells);
  return out;
}

SphereVotes::SphereVotes(const VoteGrid& vote_grid, const VoteRadii& radii) : grid(vote_grid) {
  for (double r = radii.min_mm; r <= radii.max_mm + 1e-9; r += radii.step_mm) {
    radii_mm.push_back(r);
    bin_of_radius.push_back(static_cast<std::size_t>((r - radii.min_mm) / radii.bin_mm));
  }
  const auto bins = static_cast<std::size_t>((radii.max_mm - radii.min_mm) / radii.bin_mm) + 1;
  convex.assign(bins, std::vector<float>(grid.cells.count(), 0.0f));
  concave.assign(bins, std::vector<float>(grid.cells.count(), 0.0f));
}

void SphereVotes::cast(const Eigen::Vector3d& edge_mm, const Eigen::Vector3d& toward_brighter) {
  for (std::size_t r = 0; r < radii_mm.size(); ++r) {
    add_vote(grid, convex[bin_of_radius[r]], edge_mm + radii_mm[r] * toward_brighter);
    add_vote(grid, concave[bin_of_radius[r]], edge_mm - radii_mm[r] * toward_brighter);
  }
}

std::vector<float> box_sum_3x3x3(const std::vector<float>& values, const Index3& n) {
  std::vector<float> a(values.size()), b(values.size());
  const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
  const std::vector<float>* src = &values;
  std::vector<float>* dst = &a;
  for (int axis = 0; axis < 3; ++axis) {
    for (std::int64_t k = 0; k < n[2]; ++k)
      for (std::int64_t j = 0; j < n[1]; ++j)
        for (std::int64_t i = 0; i < n[0]; ++i) {
          const std::int64_t at[3] = {i, j, k};
          const std::int64_t v = i + n[0] * (j + n[1] * k);
          float s = (*src)[static_cast<std::size_t>(v)];
          if (at[axis] > 0) s += (*src)[static_cast<std::size_t>(v - stride[axis])];
          if (at[axis] + 1 < n[axis]) s += (*src)[static_cast<std::size_t>(v + stride[axis])];
          (*dst)[static_cast<std::size_t>(v)] = s;
        }
    src = dst;
    dst = dst == &a ? &b : &a;
  }
  return *src;
}

std::vector<Index3> local_maxima(const std::vector<float>& values, const Index3& n,
                                 double at_least, PlateauRule plateau) {
  std::vector<Index3> out;
  const Grid cells{{0, 0, 0}, n};
  for (std::int64_t k = 1; k + 1 < n[2]; ++k)
    for (std::int64_t j = 1; j + 1 < n[1]; ++j)
      for (std::int64_t i = 1; i + 1 < n[0]; ++i) {
        const std::size_t v = cells.index(i, j, k);
        const float here = values[v];
        if (static_cast<double>(here) < at_least) continue;
        bool is_max = true;
        for (int dk = -1; dk <= 1 && is_max; ++dk)
          for (int dj = -1; dj <= 1 && is_max; ++dj)
            for (int di = -1; di <= 1 && is_max; ++di) {
              const std::size_t w = cells.index(i + di, j + dj, k + dk);
              const float there = values[w];
              is_max = !(there > here ||
                         (plateau == PlateauRule::lowest_index && there == here && w < v));
            }
        if (is_max) out.push_back({i, j, k});
      }
  return out;
}

std::vector<Eigen::Vector3d> fibonacci_directions(int count) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(count));
  const double golden_angle = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / count, rho = std::sqrt(1.0 - z * z);
    out.emplace_back(rho * std::cos(golden_angle * i), rho * std::sin(golden_angle * i), z);
  }
  return out;
}

}  // namespace coxa::seg
