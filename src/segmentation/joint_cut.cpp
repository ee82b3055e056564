// Pelvis and femur split across the joint space by a minimum cut (Boykov-Kolmogorov max-flow,
// Boost.Graph), in the spirit of Krčah, Székely and Blanc (ISBI 2011): where the threshold
// joins the femoral head to the acetabulum, the cut between a femur seed and a pelvis seed
// runs along the surface that is cheapest to cut, and cutting is cheap where the CT shows a
// dark plate (the joint space, even one narrower than a voxel: sheetness.cpp) and where there
// is no bone at all (the joint space the threshold did resolve).
//
// The seeds come from the femoral head found by the Hough transform (head_hough.cpp): inside
// the head (radius r - 4 mm about its centre) is femur. Outside a ball of radius r_out, the
// joined component falls apart into pieces; the piece leaving the ball along the femoral neck
// (lateral and inferior of the head) is femur, the other pieces leaving it are pelvis. r_out
// starts 6 mm beyond the head's surface (past the joint space and the acetabular subchondral
// plate) and widens to 10 and 14 mm where the pieces are still joined outside it (a fused rim,
// an osteophyte). The cut is computed on an isotropic resampling of the CT around the head, so
// slice spacing does not bias it; its labels are then carried back to the CT grid.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/property_map/property_map.hpp>
#include <cmath>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

constexpr std::uint8_t pelvis = label_pelvis, femur = label_femur;
constexpr double inner_margin_mm = 4.0;  // femur seed: well inside the head, its shell included
constexpr double capacity_floor = 0.02;  // relative cost of cutting where nothing resists
const std::vector<double> sheet_scales_mm{1.0, 1.5};
constexpr double joint_offset_mm = 1.0;      // the prior's femur/pelvis border beyond the head
constexpr double prior_ramp_mm = 3.0;        // its lean reaches full weight this far from it
constexpr double prior_weight_per_mm = 1.0;  // full lean per mm^3, against face costs per mm^2
const double neck_cone_cos = std::cos(0.8);    // the neck: within 45 degrees of where it leaves

// The neck leaves the head laterally and inferiorly (neck-shaft angle about 130 degrees).
Eigen::Vector3d neck_direction(double lateral_x) {
  return Eigen::Vector3d(lateral_x * std::cos(0.7), 0.0, -std::sin(0.7)).normalized();
}

struct Pieces {
  std::vector<std::uint8_t> label;  // per CT-grid voxel of `grid`: femur / pelvis / 0
  Eigen::Vector3d neck_exit{0, 0, 0};  // unit: where the femur piece leaves the ball
  bool ok = false;
  std::string why;
};

// The component outside the ball of radius r_out about the head: which pieces are femur and
// pelvis. Fails when the piece leaving along the neck also reaches well above the head (the
// pelvis is still joined to it outside the ball).
Pieces outer_pieces(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& component,
                    const SphereCandidate& head, double r_out, double lateral_x) {
  Pieces out;
  const Frame frame = ctx.frame(grid);
  std::vector<std::uint8_t> outside;
  assign_buffer(outside, grid.count());
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < grid.n[1]; ++j)
      for (std::int64_t i = 0; i < grid.n[0]; ++i) {
        const std::size_t v = grid.index(i, j, k);
        if (!component[v]) continue;
        const Eigen::Vector3d p =
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        outside[v] = (p - head.center).norm() > r_out ? 1 : 0;
      }
  const Runs runs = extract_runs(outside, grid, true, ctx.threads);
  const Labelling pieces = connect_runs(runs, grid);
  // Per piece: voxels leaving the ball (within a few mm of it) and their mean direction.
  std::vector<Eigen::Vector3d> exit_dir(pieces.count, Eigen::Vector3d::Zero());
  std::vector<std::int64_t> exits(pieces.count, 0), size(pieces.count, 0);
  std::vector<double> top(pieces.count, -1e300);
  const double exit_band = r_out + 2.0 * ctx.spacing.maxCoeff();
  for (std::int64_t row = 0; row < grid.rows(); ++row) {
    const std::int64_t j = row % grid.n[1], k = row / grid.n[1];
    for (auto r = runs.row_begin[static_cast<std::size_t>(row)];
         r < runs.row_begin[static_cast<std::size_t>(row) + 1]; ++r) {
      const std::uint32_t id = pieces.of_run[r];
      for (std::int32_t i = runs.begin[r]; i < runs.end[r]; ++i) {
        const Eigen::Vector3d p = frame.at(i, static_cast<double>(j), static_cast<double>(k));
        ++size[id];
        top[id] = std::max(top[id], p.z());
        const Eigen::Vector3d d = p - head.center;
        const double len = d.norm();
        if (len <= exit_band) {
          exit_dir[id] += d / len;
          ++exits[id];
        }
      }
    }
  }
  const Eigen::Vector3d neck = neck_direction(lateral_x);
  const std::int64_t floor = 50;
  int femur_piece = -1;
  double best = 0.25;  // the neck leaves within about 75 degrees of its nominal direction
  for (std::uint32_t id = 0; id < pieces.count; ++id) {
    if (exits[id] < floor) continue;
    const double along = (exit_dir[id] / static_cast<double>(exits[id])).dot(neck);
    if (along > best) {
      best = along;
      femur_piece = static_cast<int>(id);
    }
  }
  if (femur_piece < 0) {
    out.why = fmt::format("no bone leaves {:.0f} mm about the head centre along the femoral neck",
                          r_out);
    return out;
  }
  const auto f = static_cast<std::size_t>(femur_piece);
  if (top[f] > head.center.z() + head.radius_mm + 15.0) {
    out.why = fmt::format("the femur is still joined to the pelvis {:.0f} mm from the head centre",
                          r_out);
    return out;
  }
  out.neck_exit = exit_dir[f].normalized();
  std::vector<std::uint8_t> value(pieces.count, 0);
  value[f] = femur;
  std::int64_t pelvis_voxels = 0;
  for (std::uint32_t id = 0; id < pieces.count; ++id)
    if (id != f && exits[id] >= floor) {
      value[id] = pelvis;
      pelvis_voxels += size[id];
    }
  if (pelvis_voxels == 0) {
    out.why = "no pelvis around the head";
    return out;
  }
  assign_buffer(out.label, grid.count());
  paint_runs(runs, pieces, value, grid, out.label, ctx.threads);
  out.ok = true;
  return out;
}

// An axis-aligned isotropic LPS grid around the head.
struct IsoGrid {
  Eigen::Vector3d origin;
  double h = 1.0;
  Index3 n{0, 0, 0};
  std::size_t count() const { return static_cast<std::size_t>(n[0] * n[1] * n[2]); }
  std::size_t index(std::int64_t a, std::int64_t b, std::int64_t c) const {
    return static_cast<std::size_t>(a + n[0] * (b + n[1] * c));
  }
  Eigen::Vector3d at(std::int64_t a, std::int64_t b, std::int64_t c) const {
    return origin + h * Eigen::Vector3d(static_cast<double>(a), static_cast<double>(b),
                                        static_cast<double>(c));
  }
};

struct EdgeProps {
  float capacity = 0;
  float residual = 0;
  boost::adjacency_list_traits<boost::vecS, boost::vecS, boost::directedS>::edge_descriptor reverse;
};
using FlowGraph =
    boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS, boost::no_property, EdgeProps>;

void add_edge_pair(FlowGraph& g, std::size_t a, std::size_t b, float ab, float ba) {
  const auto e = boost::add_edge(a, b, g).first;
  const auto r = boost::add_edge(b, a, g).first;
  g[e].capacity = ab;
  g[r].capacity = ba;
  g[e].reverse = r;
  g[r].reverse = e;
}

}  // namespace

JointCut cut_across_joint(const Context& ctx, const Grid& grid,
                          const std::vector<std::uint8_t>& component,
                          const std::vector<std::uint8_t>& filled, const SphereCandidate& head,
                          double lateral_x) {
  JointCut cut;
  const HuVolume& ct = *ctx.ct;
  const Eigen::Vector3d c = head.center;
  const double r = head.radius_mm, r_in = r - inner_margin_mm;
  Pieces pieces;
  double r_out = 0;
  for (double beyond : {6.0, 10.0, 14.0}) {
    r_out = r + beyond;
    pieces = outer_pieces(ctx, grid, component, head, r_out, lateral_x);
    if (pieces.ok) break;
  }
  if (!pieces.ok) {
    cut.why = pieces.why;
    return cut;
  }

  // The isotropic grid: voxel size from the CT's finest spacing, within [0.6, 1] mm.
  IsoGrid iso;
  iso.h = std::clamp(ctx.spacing.minCoeff(), 0.6, 1.0);
  const double half = r_out + 2 * iso.h;
  iso.origin = c.array() - half;
  for (int a = 0; a < 3; ++a) iso.n[a] = static_cast<std::int64_t>(std::ceil(2 * half / iso.h)) + 1;
  const std::size_t count = iso.count();
  std::vector<float> hu(count);
  // Per iso voxel: 0 outside the filled component, 1 femur seed, 2 in the band, 3 outer femur,
  // 4 outer pelvis, 5 outer other.
  enum : std::uint8_t { none, seed_femur, band, outer_femur, outer_pelvis, outer_other };
  std::vector<std::uint8_t> role(count, none);
  const auto grid_voxel = [&](const Eigen::Vector3d& p) -> std::int64_t {
    const Eigen::Vector3d x = ct.geometry.to_index(p);
    const std::int64_t ijk[3] = {std::llround(x.x()) - grid.lo[0], std::llround(x.y()) - grid.lo[1],
                                 std::llround(x.z()) - grid.lo[2]};
    for (int a = 0; a < 3; ++a)
      if (ijk[a] < 0 || ijk[a] >= grid.n[a]) return -1;
    return static_cast<std::int64_t>(grid.index(ijk[0], ijk[1], ijk[2]));
  };
  for_chunks(iso.n[2], ctx.threads, [&](std::int64_t, std::int64_t k0, std::int64_t k1) {
    for (std::int64_t k = k0; k < k1; ++k)
      for (std::int64_t j = 0; j < iso.n[1]; ++j)
        for (std::int64_t i = 0; i < iso.n[0]; ++i) {
          const std::size_t v = iso.index(i, j, k);
          const Eigen::Vector3d p = iso.at(i, j, k);
          hu[v] = static_cast<float>(trilinear_hu(ct, p));
          const std::int64_t g = grid_voxel(p);
          if (g < 0 || !filled[static_cast<std::size_t>(g)]) continue;
          const double d = (p - c).norm();
          if (d < r_in) {
            role[v] = seed_femur;
          } else if (d <= r_out) {
            role[v] = band;
          } else {
            const std::uint8_t l = pieces.label[static_cast<std::size_t>(g)];
            role[v] = l == femur ? outer_femur : l == pelvis ? outer_pelvis : outer_other;
          }
        }
  });
  const std::vector<float> valley = dark_sheetness(hu, iso.n, iso.h, sheet_scales_mm, ctx.threads);

  // Nodes: the band's voxels. Intensity scale: the 90th percentile of the band's HU (cortex).
  std::vector<std::int32_t> node(count, -1);
  std::vector<float> band_hu;
  std::int32_t nodes = 0;
  for (std::size_t v = 0; v < count; ++v)
    if (role[v] == band) {
      node[v] = nodes++;
      band_hu.push_back(std::min(hu[v], 1600.0f));  // metal does not set the scale
    }
  if (nodes == 0) {
    cut.why = "no bone around the head";
    return cut;
  }
  std::nth_element(band_hu.begin(), band_hu.begin() + static_cast<std::ptrdiff_t>(band_hu.size() * 9 / 10),
                   band_hu.end());
  const double hu_ref = std::max(300.0, static_cast<double>(band_hu[band_hu.size() * 9 / 10]));
  // Cutting the face between two voxels costs its area times how bone-like they are (a
  // quarter for the dimmest bone, all for cortex), cut by up to 90 % where both lie in a dark
  // plate, plus a floor. Both: a face on the plate's rim is as dear as bone, so the cut stays
  // inside the plate; and within it the darker faces stay cheaper, so it runs along the
  // plate's darkest surface rather than anywhere in the width the Hessian sees.
  const double face_mm2 = iso.h * iso.h;
  const auto capacity = [&](std::size_t a, std::size_t b) {
    const double bone = std::clamp(0.5 * (std::min(hu[a], 1600.0f) + std::min(hu[b], 1600.0f)) / hu_ref, 0.0, 1.0);
    const double open = std::min(valley[a], valley[b]);
    return static_cast<float>(face_mm2 *
                              (capacity_floor + (0.25 + 0.75 * bone) * (1.0 - 0.9 * open)));
  };
  FlowGraph g(static_cast<std::size_t>(nodes) + 2);
  const std::size_t source = static_cast<std::size_t>(nodes), sink = source + 1;
  std::vector<float> to_source(static_cast<std::size_t>(nodes), 0.0f),
      to_sink(static_cast<std::size_t>(nodes), 0.0f);
  const std::int64_t stride[3] = {1, iso.n[0], iso.n[0] * iso.n[1]};
  for (std::int64_t k = 0; k < iso.n[2]; ++k)
    for (std::int64_t j = 0; j < iso.n[1]; ++j)
      for (std::int64_t i = 0; i < iso.n[0]; ++i) {
        const std::size_t v = iso.index(i, j, k);
        if (node[v] < 0) continue;
        const std::int64_t at[3] = {i, j, k};
        for (int a = 0; a < 3; ++a)
          for (int step : {-1, 1}) {
            if (at[a] + step < 0 || at[a] + step >= iso.n[a]) continue;
            const auto u = static_cast<std::size_t>(static_cast<std::int64_t>(v) + step * stride[a]);
            const float w = capacity(v, u);
            const auto nv = static_cast<std::size_t>(node[v]);
            if (node[u] >= 0) {
              if (step > 0) add_edge_pair(g, nv, static_cast<std::size_t>(node[u]), w, w);
            } else if (role[u] == seed_femur || role[u] == outer_femur) {
              to_source[nv] += w;
            } else if (role[u] == outer_pelvis) {
              to_sink[nv] += w;
            }
          }
      }
  // The regional term: the head is a sphere, so a band voxel leans to femur inside the sphere
  // through the joint space (the head's surface plus joint_offset_mm) and to pelvis outside
  // it, more the farther it lies from it (full weight at prior_ramp_mm), except toward the
  // neck, where the femur continues. Where the CT shows
  // the joint space the boundary term wins; where a thick slice has fused head and acetabulum
  // this keeps the cut on the sphere instead of letting it shrink onto the thin acetabular
  // walls at the band's outer edge.
  const double voxel_mm3 = iso.h * iso.h * iso.h, r_joint = r + joint_offset_mm;
  for (std::int64_t k = 0; k < iso.n[2]; ++k)
    for (std::int64_t j = 0; j < iso.n[1]; ++j)
      for (std::int64_t i = 0; i < iso.n[0]; ++i) {
        const std::size_t v = iso.index(i, j, k);
        if (node[v] < 0) continue;
        const Eigen::Vector3d q = iso.at(i, j, k) - c;
        const double lean = std::clamp((q.norm() - r_joint) / prior_ramp_mm, -1.0, 1.0);
        const auto nv = static_cast<std::size_t>(node[v]);
        const bool toward_neck = q.dot(pieces.neck_exit) > neck_cone_cos * q.norm();
        if (lean > 0 && !toward_neck) to_sink[nv] += static_cast<float>(prior_weight_per_mm * voxel_mm3 * lean);
        if (lean < 0) to_source[nv] += static_cast<float>(prior_weight_per_mm * voxel_mm3 * -lean);
      }
  for (std::int32_t n = 0; n < nodes; ++n) {
    const auto nn = static_cast<std::size_t>(n);
    if (to_source[nn] > 0) add_edge_pair(g, source, nn, to_source[nn], 0.0f);
    if (to_sink[nn] > 0) add_edge_pair(g, nn, sink, to_sink[nn], 0.0f);
  }
  const std::size_t vertex_count = boost::num_vertices(g);
  std::vector<boost::default_color_type> color(vertex_count);
  std::vector<long> distance(vertex_count);
  std::vector<boost::graph_traits<FlowGraph>::edge_descriptor> predecessor(vertex_count);
  const auto index = boost::get(boost::vertex_index, g);
  cut.flow = boost::boykov_kolmogorov_max_flow(
      g, boost::get(&EdgeProps::capacity, g), boost::get(&EdgeProps::residual, g),
      boost::get(&EdgeProps::reverse, g), boost::make_iterator_property_map(predecessor.begin(), index),
      boost::make_iterator_property_map(color.begin(), index),
      boost::make_iterator_property_map(distance.begin(), index), index, source, sink);

  // How much of the cut runs through an open joint space: faces between a femur and a pelvis
  // voxel (of the band, or a seed next to it) where the CT shows a dark plate or no bone.
  {
    double open_area = 0, cut_area = 0;
    const auto side_of = [&](std::size_t u) -> int {  // 2 femur, 1 pelvis, 0 neither
      if (node[u] >= 0) {
        const auto tree = color[static_cast<std::size_t>(node[u])];
        return tree == boost::black_color ? 2 : 1;
      }
      return role[u] == seed_femur || role[u] == outer_femur ? 2 : role[u] == outer_pelvis ? 1 : 0;
    };
    for (std::int64_t k = 0; k < iso.n[2]; ++k)
      for (std::int64_t j = 0; j < iso.n[1]; ++j)
        for (std::int64_t i = 0; i < iso.n[0]; ++i) {
          const std::size_t v = iso.index(i, j, k);
          const std::int64_t at[3] = {i, j, k};
          const int sv = node[v] >= 0 ? side_of(v) : 0;
          if (sv == 0) continue;
          for (int a = 0; a < 3; ++a)
            for (int step : {-1, 1}) {
              if (at[a] + step < 0 || at[a] + step >= iso.n[a]) continue;
              const auto u = static_cast<std::size_t>(static_cast<std::int64_t>(v) + step * stride[a]);
              const int su = side_of(u);
              if (su == 0 || su == sv || (node[u] >= 0 && step < 0)) continue;
              cut_area += face_mm2;
              if (std::min(valley[v], valley[u]) >= 0.5 || 0.5 * (hu[v] + hu[u]) < ctx.threshold_hu)
                open_area += face_mm2;
            }
        }
    cut.open_fraction = cut_area > 0 ? open_area / cut_area : 0;
    cut.cut_area_mm2 = cut_area;
  }
  // Back to the CT grid: inside the ball the iso labels (nearest iso voxel), outside it the
  // pieces; the rest of the component (pieces too small to count) stays unlabelled for the
  // caller's region growing.
  assign_buffer(cut.labels, grid.count());
  const Frame frame = ctx.frame(grid);
  std::int64_t cut_femur = 0, cut_pelvis = 0;
  for (std::int64_t k = 0; k < grid.n[2]; ++k)
    for (std::int64_t j = 0; j < grid.n[1]; ++j)
      for (std::int64_t i = 0; i < grid.n[0]; ++i) {
        const std::size_t v = grid.index(i, j, k);
        if (!filled[v]) continue;
        const Eigen::Vector3d p =
            frame.at(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const double d = (p - c).norm();
        if (d > r_out) {
          cut.labels[v] = pieces.label[v];
          continue;
        }
        if (d < r_in) {
          cut.labels[v] = femur;
          continue;
        }
        const Eigen::Vector3d x = (p - iso.origin) / iso.h;
        const std::int64_t a = std::llround(x.x()), b = std::llround(x.y()), cc = std::llround(x.z());
        if (a < 0 || b < 0 || cc < 0 || a >= iso.n[0] || b >= iso.n[1] || cc >= iso.n[2]) continue;
        const std::int32_t n = node[iso.index(a, b, cc)];
        if (n < 0) continue;
        const auto tree = color[static_cast<std::size_t>(n)];
        // The source side of the minimum cut is the source's search tree; every other node
        // (the sink's tree and the free ones) lies on the sink side.
        if (tree == boost::black_color) {
          cut.labels[v] = femur;
          ++cut_femur;
        } else {
          cut.labels[v] = pelvis;
          ++cut_pelvis;
        }
      }
  cut.r_out_mm = r_out;
  cut.ok = true;
  spdlog::debug("segmentation: cut across the joint of the head at ({:.1f}, {:.1f}, {:.1f}) r {:.1f}: "
                "{} band nodes at {:.2f} mm, r_out {:.0f} mm, flow {:.0f}, band voxels femur {} "
                "pelvis {}, cut {:.0f} mm^2, {:.0f} % of it open",
                c.x(), c.y(), c.z(), r, nodes, iso.h, r_out, cut.flow, cut_femur, cut_pelvis,
                cut.cut_area_mm2, 100 * cut.open_fraction);
  return cut;
}

}  // namespace coxa::seg
