// The phantom's bone surfaces as meshes (coxa/phantom.hpp): crop, dilated label masks, and the
// iso-surface of each bone at the segmentation threshold.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "coxa/error.hpp"
#include "coxa/iso_surface.hpp"
#include "imaging/phantom_detail.hpp"
#include "coxa/mesh_smoothing.hpp"
#include "coxa/phantom.hpp"

namespace coxa {

namespace {

struct IndexBox {
  std::array<std::int64_t, 3> lo{}, hi{};  // inclusive
};

IndexBox crop_box(const VolumeGeometry& g, const Eigen::Vector3d& center_lps, double half_mm) {
  IndexBox b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = 0;
    b.hi[a] = g.dims[a] - 1;
  }
  if (half_mm <= 0) return b;
  // The box's 8 corners in index space bound it whatever the direction.
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner =
        center_lps + half_mm * Eigen::Vector3d(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1);
    const Eigen::Vector3d x = g.to_index(corner);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], x[a]);
      hi[a] = std::max(hi[a], x[a]);
    }
  }
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(lo[a])), 0, g.dims[a] - 1);
    b.hi[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(hi[a])), 0, g.dims[a] - 1);
  }
  return b;
}

// Voxels within `radius` (chessboard distance) of `bone`'s label and not of another bone.
LabelVolume dilated_mask(const LabelVolume& labels, std::uint8_t bone, int radius) {
  LabelVolume m;
  m.geometry = labels.geometry;
  m.data.assign(labels.data.size(), 0);
  for (std::size_t v = 0; v < labels.data.size(); ++v) m.data[v] = labels.data[v] == bone;
  const auto& d = labels.geometry.dims;
  for (int step = 0; step < radius; ++step) {
    std::vector<std::uint8_t> next = m.data;
    for (std::int64_t k = 0; k < d[2]; ++k)
      for (std::int64_t j = 0; j < d[1]; ++j)
        for (std::int64_t i = 0; i < d[0]; ++i) {
          if (!m.at(i, j, k)) continue;
          for (std::int64_t dk = -1; dk <= 1; ++dk)
            for (std::int64_t dj = -1; dj <= 1; ++dj)
              for (std::int64_t di = -1; di <= 1; ++di) {
                if (!labels.geometry.inside(i + di, j + dj, k + dk)) continue;
                const auto n = static_cast<std::size_t>(labels.geometry.index(i + di, j + dj, k + dk));
                if (labels.data[n] == label_background || labels.data[n] == bone) next[n] = 1;
              }
        }
    m.data.swap(next);
  }
  return m;
}

// Whether every voxel within chessboard distance `radius` of (i, j, k) carries `bone`.
bool deep_inside(const LabelVolume& labels, std::int64_t i, std::int64_t j, std::int64_t k,
                 std::uint8_t bone, int radius) {
  for (std::int64_t dk = -radius; dk <= radius; ++dk)
    for (std::int64_t dj = -radius; dj <= radius; ++dj)
      for (std::int64_t di = -radius; di <= radius; ++di)
        if (!labels.geometry.inside(i + di, j + dj, k + dk) || labels.at(i + di, j + dj, k + dk) != bone)
          return false;
  return true;
}

template <typename T, typename U>
Volume<U> crop(const Volume<T>& v, const IndexBox& b) {
  Volume<U> out;
  out.geometry = v.geometry;
  for (int a = 0; a < 3; ++a) out.geometry.dims[a] = b.hi[a] - b.lo[a] + 1;
  out.geometry.origin_mm = v.geometry.to_lps(
      Eigen::Vector3d(static_cast<double>(b.lo[0]), static_cast<double>(b.lo[1]), static_cast<double>(b.lo[2])));
  out.data.reserve(static_cast<std::size_t>(out.geometry.voxel_count()));
  for (std::int64_t k = b.lo[2]; k <= b.hi[2]; ++k)
    for (std::int64_t j = b.lo[1]; j <= b.hi[1]; ++j)
      for (std::int64_t i = b.lo[0]; i <= b.hi[0]; ++i) out.data.push_back(static_cast<U>(v.at(i, j, k)));
  return out;
}

}  // namespace

double phantom_bone_surface_hu() {
  return 0.5 * (static_cast<double>(phantom_detail::hu_cortical) + phantom_detail::hu_fluid);
}

PhantomMeshes make_phantom_meshes(const HuVolume& ct, const LabelVolume& labels, double iso_hu,
                                  const Eigen::Vector3d& hip_center_lps,
                                  double crop_half_width_mm) {
  if (labels.geometry.dims != ct.geometry.dims)
    throw InputError(fmt::format("phantom meshes: the labels are {} x {} x {} voxels; expected the "
                                 "CT's {} x {} x {}",
                                 labels.geometry.dims[0], labels.geometry.dims[1],
                                 labels.geometry.dims[2], ct.geometry.dims[0], ct.geometry.dims[1],
                                 ct.geometry.dims[2]));
  if (!std::isfinite(crop_half_width_mm) || crop_half_width_mm < 0)
    throw InputError(fmt::format("phantom meshes: the crop half-width is {} mm; expected 0 (no "
                                 "crop) or a positive number", crop_half_width_mm));
  const IndexBox box = crop_box(ct.geometry, hip_center_lps, crop_half_width_mm);
  FloatVolume field = crop<std::int16_t, float>(ct, box);
  // A tool exports the surface of the filled bone: trabecular bone below the iso-value must not
  // give the cortex an inner surface, so the bones' interiors (a voxel and more inside their
  // labels, clear of the blurred edge) are raised to cortical bone.
  for (std::int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
    for (std::int64_t j = box.lo[1]; j <= box.hi[1]; ++j)
      for (std::int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        const std::uint8_t bone = labels.at(i, j, k);
        if (bone == label_background || !deep_inside(labels, i, j, k, bone, 1)) continue;
        float& v = field.data[static_cast<std::size_t>(field.geometry.index(i - box.lo[0], j - box.lo[1], k - box.lo[2]))];
        v = std::max(v, phantom_detail::hu_cortical);
      }
  PhantomMeshes out;
  for (const std::uint8_t bone : {std::uint8_t{label_pelvis}, std::uint8_t{label_femur}}) {
    const LabelVolume mask =
        crop<std::uint8_t, std::uint8_t>(dilated_mask(labels, bone, k_phantom_mesh_dilation_voxels), box);
    TriangleMesh& m = bone == label_pelvis ? out.pelvis : out.femur;
    m = extract_iso_surface(field, iso_hu, {&mask, 1});
    // As a segmentation tool exports it: faired, so a voxel's facets are not in the normals.
    taubin_smooth(m, k_phantom_mesh_smoothing_passes);
  }
  return out;
}

}  // namespace coxa
