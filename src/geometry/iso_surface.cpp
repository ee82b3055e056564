// Marching tetrahedra (include/coxa/iso_surface.hpp). Written here rather than taken from ITK:
// itk::BinaryMask3DMeshSource (ITK 5.2) runs marching cubes on a binary mask and puts every
// vertex at an edge's midpoint (fixed 0.5 offsets), so its surface is quantised to half a
// voxel whatever the smoothing of the mask; a bone surface at a HU threshold needs the
// crossing interpolated from the HU itself (docs/dependencies.md).
#include "coxa/iso_surface.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

#include "coxa/error.hpp"

namespace coxa {

namespace {

// The corners of a cube by bit code: bit 0 +i, bit 1 +j, bit 2 +k.
constexpr std::array<std::array<int, 3>, 8> k_corner = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                                         {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}};

// The Kuhn triangulation: one tetrahedron per order of the axes, the monotone path
// 0 -> e_a -> e_a + e_b -> 7. Every edge joins corners u subset-of w, so it is named by its
// lower end and the bits w ^ u, the same name in every cube and tetrahedron that share it.
constexpr std::array<std::array<int, 4>, 6> k_tets = {{{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                                       {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}}};

// A crossing this close to an edge's end (as a fraction of the edge) is put on that end.
constexpr double k_snap = 1e-3;
constexpr double k_min_area_mm2 = 1e-9;

class Extractor {
 public:
  Extractor(const FloatVolume& f, double iso, const IsoSurfaceMask& m)
      : f_(f), g_(f.geometry), iso_(iso), mask_(m),
        px_(g_.dims[0] + 2), py_(g_.dims[1] + 2) {}

  TriangleMesh run() {
    const std::int64_t nx = g_.dims[0], ny = g_.dims[1], nz = g_.dims[2];
    // Inside flags on the grid padded by one voxel of "outside" all round, so the surface
    // closes at the volume's border.
    inside_.assign(static_cast<std::size_t>(px_ * py_ * (nz + 2)), 0);
    for (std::int64_t k = 0; k < nz; ++k)
      for (std::int64_t j = 0; j < ny; ++j)
        for (std::int64_t i = 0; i < nx; ++i)
          if (present(i, j, k) && f_.at(i, j, k) >= iso_) inside_[padded(i, j, k)] = 1;
    for (std::int64_t k = -1; k < nz; ++k)
      for (std::int64_t j = -1; j < ny; ++j)
        for (std::int64_t i = -1; i < nx; ++i) cube(i, j, k);
    return std::move(mesh_);
  }

 private:
  std::size_t padded(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::size_t>((i + 1) + px_ * ((j + 1) + py_ * (k + 1)));
  }
  bool present(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (!g_.inside(i, j, k)) return false;
    return !mask_.mask || mask_.mask->at(i, j, k) == mask_.label;
  }

  void cube(std::int64_t i, std::int64_t j, std::int64_t k) {
    std::array<bool, 8> in{};
    int count = 0;
    for (int c = 0; c < 8; ++c) {
      in[static_cast<std::size_t>(c)] =
          inside_[padded(i + k_corner[c][0], j + k_corner[c][1], k + k_corner[c][2])] != 0;
      count += in[static_cast<std::size_t>(c)];
    }
    if (count == 0 || count == 8) return;
    for (const auto& tet : k_tets) tetrahedron(i, j, k, tet, in);
  }

  // The vertex on the edge between cube corners u and w (one inside, one outside).
  std::int32_t vertex(std::int64_t i, std::int64_t j, std::int64_t k, int u, int w) {
    if ((u & w) != u) std::swap(u, w);  // u is the lower end
    const std::int64_t ai = i + k_corner[u][0], aj = j + k_corner[u][1], ak = k + k_corner[u][2];
    const std::int64_t bi = i + k_corner[w][0], bj = j + k_corner[w][1], bk = k + k_corner[w][2];
    // Where the field crosses iso along the edge, from the lower end; an end outside the
    // volume or the mask has no value, and the surface closes half way.
    double t = 0.5;
    if (present(ai, aj, ak) && present(bi, bj, bk)) {
      const double va = f_.at(ai, aj, ak), vb = f_.at(bi, bj, bk);
      t = (iso_ - va) / (vb - va);  // va != vb: exactly one end is >= iso
    }
    std::uint64_t key;
    if (t < k_snap) {
      key = static_cast<std::uint64_t>(padded(ai, aj, ak)) * 8;
      t = 0;
    } else if (t > 1 - k_snap) {
      key = static_cast<std::uint64_t>(padded(bi, bj, bk)) * 8;
      t = 1;
    } else {
      key = static_cast<std::uint64_t>(padded(ai, aj, ak)) * 8 + static_cast<std::uint64_t>(u ^ w);
    }
    const auto [it, fresh] = index_.try_emplace(key, static_cast<std::int32_t>(mesh_.vertices_mm.size()));
    if (fresh) {
      const Eigen::Vector3d a(static_cast<double>(ai), static_cast<double>(aj), static_cast<double>(ak));
      const Eigen::Vector3d b(static_cast<double>(bi), static_cast<double>(bj), static_cast<double>(bk));
      mesh_.vertices_mm.push_back(g_.to_lps(a + t * (b - a)));
    }
    return it->second;
  }

  Eigen::Vector3d corner_lps(std::int64_t i, std::int64_t j, std::int64_t k, int c) const {
    return g_.to_lps(Eigen::Vector3d(static_cast<double>(i + k_corner[c][0]),
                                     static_cast<double>(j + k_corner[c][1]),
                                     static_cast<double>(k + k_corner[c][2])));
  }

  void tetrahedron(std::int64_t i, std::int64_t j, std::int64_t k, const std::array<int, 4>& tet,
                   const std::array<bool, 8>& in) {
    std::array<int, 4> ins{}, outs{};
    int n_in = 0, n_out = 0;
    for (int c : tet) (in[static_cast<std::size_t>(c)] ? ins[n_in++] : outs[n_out++]) = c;
    if (n_in == 0 || n_out == 0) return;
    // The iso-surface is planar in a tetrahedron and separates its inside corners from its
    // outside ones, so "outward" is the direction from the former's centroid to the latter's.
    Eigen::Vector3d c_in = Eigen::Vector3d::Zero(), c_out = Eigen::Vector3d::Zero();
    for (int a = 0; a < n_in; ++a) c_in += corner_lps(i, j, k, ins[a]) / n_in;
    for (int a = 0; a < n_out; ++a) c_out += corner_lps(i, j, k, outs[a]) / n_out;
    const Eigen::Vector3d outward = c_out - c_in;
    if (n_in == 1 || n_out == 1) {
      const int lone = n_in == 1 ? ins[0] : outs[0];
      const auto& others = n_in == 1 ? outs : ins;
      emit({vertex(i, j, k, lone, others[0]), vertex(i, j, k, lone, others[1]),
            vertex(i, j, k, lone, others[2])},
           outward);
    } else {  // a quad: the cycle a-c, a-d, b-d, b-c (in: a, b; out: c, d)
      const std::int32_t ac = vertex(i, j, k, ins[0], outs[0]), ad = vertex(i, j, k, ins[0], outs[1]);
      const std::int32_t bd = vertex(i, j, k, ins[1], outs[1]), bc = vertex(i, j, k, ins[1], outs[0]);
      emit({ac, ad, bd}, outward);
      emit({ac, bd, bc}, outward);
    }
  }

  void emit(std::array<std::int32_t, 3> t, const Eigen::Vector3d& outward) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return;  // collapsed by a snap
    const Eigen::Vector3d& a = mesh_.vertices_mm[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d n = (mesh_.vertices_mm[static_cast<std::size_t>(t[1])] - a)
                                  .cross(mesh_.vertices_mm[static_cast<std::size_t>(t[2])] - a);
    if (0.5 * n.norm() < k_min_area_mm2) return;
    if (n.dot(outward) < 0) std::swap(t[1], t[2]);
    mesh_.triangles.push_back(t);
  }

  const FloatVolume& f_;
  const VolumeGeometry& g_;
  const double iso_;
  const IsoSurfaceMask mask_;
  const std::int64_t px_, py_;
  std::vector<std::uint8_t> inside_;
  std::unordered_map<std::uint64_t, std::int32_t> index_;
  TriangleMesh mesh_;
};

}  // namespace

TriangleMesh extract_iso_surface(const FloatVolume& field, double iso_value,
                                 const IsoSurfaceMask& restrict_to) {
  if (!std::isfinite(iso_value))
    throw InputError(fmt::format("iso-surface: the iso-value is {}; expected a finite number", iso_value));
  if (field.data.size() != static_cast<std::size_t>(field.geometry.voxel_count()))
    throw InputError(fmt::format("iso-surface: the volume holds {} values; expected {} (its dims)",
                                 field.data.size(), field.geometry.voxel_count()));
  if (restrict_to.mask && restrict_to.mask->geometry.dims != field.geometry.dims) {
    const auto& a = restrict_to.mask->geometry.dims;
    const auto& b = field.geometry.dims;
    throw InputError(fmt::format("iso-surface: the mask is {} x {} x {} voxels; expected the "
                                 "volume's {} x {} x {}",
                                 a[0], a[1], a[2], b[0], b[1], b[2]));
  }
  return Extractor(field, iso_value, restrict_to).run();
}

TriangleMesh extract_iso_surface(const HuVolume& ct, double iso_hu, const IsoSurfaceMask& restrict_to) {
  FloatVolume f;
  f.geometry = ct.geometry;
  f.data.assign(ct.data.begin(), ct.data.end());
  return extract_iso_surface(f, iso_hu, restrict_to);
}

}  // namespace coxa
