// From the label file's grid to the CT's: whether they are the same grid, whether the labels
// agree with the CT's geometry at all (docs/external-labels.md, "Geometry"), and the
// nearest-neighbour resampling.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "coxa/error.hpp"
#include "segmentation/label_import_detail.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa::labelfile {

namespace {

namespace fs = std::filesystem;

// Index of `from` -> continuous index of `to`: to_index(from.to_lps(ijk)) = a * ijk + b.
struct IndexMap {
  Eigen::Matrix3d a;
  Eigen::Vector3d b;
  IndexMap(const VolumeGeometry& from, const VolumeGeometry& to) {
    const Eigen::Matrix3d to_inverse = to.spacing_mm.cwiseInverse().asDiagonal() * to.direction.transpose();
    a = to_inverse * from.direction * from.spacing_mm.asDiagonal();
    b = to_inverse * (from.origin_mm - to.origin_mm);
  }
  Eigen::Vector3d operator()(const Eigen::Vector3d& ijk) const { return a * ijk + b; }
};

// The LPS bounding box of a grid's voxels (their faces, half a voxel beyond the centres).
struct Box {
  Eigen::Vector3d lo, hi;
};
Box bounds(const VolumeGeometry& g) {
  Box box{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d ijk;
    for (int a = 0; a < 3; ++a)
      ijk[a] = (corner >> a & 1) ? static_cast<double>(g.dims[static_cast<std::size_t>(a)]) - 0.5 : -0.5;
    const Eigen::Vector3d p = g.to_lps(ijk);
    box.lo = box.lo.cwiseMin(p);
    box.hi = box.hi.cwiseMax(p);
  }
  return box;
}

std::string box_text(const Box& b) {
  return fmt::format("x [{:.1f}, {:.1f}], y [{:.1f}, {:.1f}], z [{:.1f}, {:.1f}] mm", b.lo.x(),
                     b.hi.x(), b.lo.y(), b.hi.y(), b.lo.z(), b.hi.z());
}

bool inside_continuous(const Eigen::Vector3d& x, const VolumeGeometry& g) {
  for (int a = 0; a < 3; ++a)
    if (!(x[a] >= -0.5 && x[a] < static_cast<double>(g.dims[static_cast<std::size_t>(a)]) - 0.5))
      return false;
  return true;
}

}  // namespace

bool same_grid(const VolumeGeometry& a, const VolumeGeometry& b) {
  if (a.dims != b.dims) return false;
  // The map a -> b is affine, so its largest displacement from the identity is at a corner.
  const IndexMap map(a, b);
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d ijk;
    for (int axis = 0; axis < 3; ++axis)
      ijk[axis] = (corner >> axis & 1) ? static_cast<double>(a.dims[static_cast<std::size_t>(axis)] - 1) : 0.0;
    if ((map(ijk) - ijk).cwiseAbs().maxCoeff() > 0.01) return false;
  }
  return true;
}

void check_against_ct(const fs::path& path, const Classified& c, const LabelMapping& m,
                      const VolumeGeometry& ct) {
  const VolumeGeometry& g = c.labels.geometry;
  const Box file_box = bounds(g), ct_box = bounds(ct);
  const bool overlap = (file_box.lo.array() < ct_box.hi.array()).all() &&
                       (ct_box.lo.array() < file_box.hi.array()).all();
  if (!overlap)
    throw InputError(fmt::format(
        "{}: the label volume does not overlap the CT: it spans {} in patient coordinates (LPS), "
        "the CT {}; expected a label file made on this CT (the same patient coordinates)",
        describe(path), box_text(file_box), box_text(ct_box)));

  // Where each labelled voxel's centre falls in the CT.
  const IndexMap to_ct(g, ct);
  std::int64_t femur_inside = 0, pelvis_inside = 0;
  const auto [nx, ny, nz] = g.dims;
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j) {
      const std::uint8_t* row = c.labels.data.data() + g.index(0, j, k);
      for (std::int64_t i = 0; i < nx; ++i) {
        if (row[i] == label_background) continue;
        const bool inside = inside_continuous(
            to_ct(Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k))), ct);
        (row[i] == label_femur ? femur_inside : pelvis_inside) += inside;
      }
    }
  const auto check = [&](const char* bone, const BoneLabel& label, std::int64_t inside,
                         std::int64_t total) {
    if (total == 0) return;
    const double fraction = static_cast<double>(inside) / static_cast<double>(total);
    if (fraction < k_min_inside_fraction)
      throw InputError(fmt::format(
          "{}: only {:.0f} % of the {} voxels of the {}, {}, lie inside the CT's field of view; "
          "expected at least {:.0f} % (a label file of another scan, or a wrong origin or "
          "direction?): the label volume spans {}, the CT {} (LPS)",
          describe(path), 100.0 * fraction, total, bone, label.description,
          100.0 * k_min_inside_fraction, box_text(file_box), box_text(ct_box)));
  };
  check("femur", m.femur, femur_inside, c.femur_voxels);
  check("pelvis", m.pelvis, pelvis_inside, c.pelvis_voxels);
}

LabelVolume resample_nearest(const LabelVolume& labels, const VolumeGeometry& target, int threads) {
  LabelVolume out;
  out.geometry = target;
  out.data.assign(static_cast<std::size_t>(target.voxel_count()), label_background);
  const VolumeGeometry& g = labels.geometry;
  const IndexMap to_source(target, g);
  const auto [nx, ny, nz] = target.dims;
  sweep::parallel_for(static_cast<std::size_t>(nz), threads, [&](std::size_t slice) {
    const auto k = static_cast<std::int64_t>(slice);
    for (std::int64_t j = 0; j < ny; ++j) {
      // Along a row the source index moves by the map's first column per voxel.
      const Eigen::Vector3d start = to_source(Eigen::Vector3d(0.0, static_cast<double>(j), static_cast<double>(k)));
      const Eigen::Vector3d step = to_source.a.col(0);
      std::uint8_t* row = out.data.data() + target.index(0, j, k);
      for (std::int64_t i = 0; i < nx; ++i) {
        const Eigen::Vector3d x = start + static_cast<double>(i) * step;
        // Tested before rounding, so that no far-off index is converted to an integer.
        if (!inside_continuous(x, g)) continue;
        const auto si = static_cast<std::int64_t>(std::floor(x.x() + 0.5));
        const auto sj = static_cast<std::int64_t>(std::floor(x.y() + 0.5));
        const auto sk = static_cast<std::int64_t>(std::floor(x.z() + 0.5));
        if (g.inside(si, sj, sk)) row[i] = labels.data[static_cast<std::size_t>(g.index(si, sj, sk))];
      }
    }
  });
  return out;
}

}  // namespace coxa::labelfile
