// Internal building blocks of segment_hip: boxes of the CT grid, run-length connected
// components, cavity filling, distance transforms, the pelvis/femur split and the femoral-head
// check. Everything works on a cropped box of the CT so a 512 x 512 x 250 scan stays cheap.
#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "coxa/model_types.hpp"
#include "geometry/ct_probe.hpp"
#include "coxa/volume.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa::seg {

using Index3 = std::array<std::int64_t, 3>;

// A box of the CT's voxel grid: box voxel (i, j, k) is CT voxel lo + (i, j, k), stored at
// i + n0 * (j + n1 * k) like the CT itself.
struct Grid {
  Index3 lo{0, 0, 0};
  Index3 n{0, 0, 0};

  std::size_t count() const { return static_cast<std::size_t>(n[0] * n[1] * n[2]); }
  std::size_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::size_t>(i + n[0] * (j + n[1] * k));
  }
  std::int64_t rows() const { return n[1] * n[2]; }
  // The box [first, last] (inclusive, in this grid's coordinates) widened by `pad` voxels per
  // axis and clipped to this grid.
  Grid sub(const Index3& first, const Index3& last, const Index3& pad) const;
};

// LPS position of a box voxel: origin + step * (i, j, k).
struct Frame {
  Eigen::Vector3d origin{0, 0, 0};
  Eigen::Matrix3d step = Eigen::Matrix3d::Identity();  // columns: LPS mm per index step

  static Frame of(const VolumeGeometry& geometry, const Grid& grid);
  Eigen::Vector3d at(double i, double j, double k) const {
    return origin + step * Eigen::Vector3d(i, j, k);
  }
};

// Trilinear HU of the CT at an LPS point, outside the volume air: the CT probe's sampler.
using geometry::trilinear_hu;

// Which box faces count as the outside when filling cavities: [axis][0 = low, 1 = high].
using Faces = std::array<std::array<bool, 2>, 3>;

// Facts about the CT every stage needs.
struct Context {
  const HuVolume* ct = nullptr;
  int threads = 1;
  Side side = Side::right;  // the hip asked for (its lateral side is -x for right, +x for left)
  int cc_axis = 2;  // index axis closest to LPS z (cranio-caudal)
  double threshold_hu = 200.0;
  Eigen::Vector3d spacing{1, 1, 1};

  // All faces of `grid`, except the cranio-caudal faces that lie on the CT's border: the field
  // of view cuts the femoral shaft there, and its marrow is open only through that face.
  Faces exterior_faces(const Grid& grid) const;
  Frame frame(const Grid& grid) const { return Frame::of(ct->geometry, grid); }
};

// Runs the body over [0, n) split into contiguous chunks, `fn(chunk, begin, end)`; the chunk
// count depends on n only, so per-chunk partial results merge the same for any thread count.
template <typename Fn>
void for_chunks(std::int64_t n, int threads, Fn&& fn) {
  if (n <= 0) return;
  const std::int64_t chunks = std::min<std::int64_t>(n, 64);
  sweep::parallel_for(static_cast<std::size_t>(chunks), threads, [&](std::size_t c) {
    const auto ci = static_cast<std::int64_t>(c);
    fn(ci, n * ci / chunks, n * (ci + 1) / chunks);
  });
}
inline std::int64_t chunk_count(std::int64_t n) { return std::min<std::int64_t>(n, 64); }

// Sizes a large work buffer to n voxels of `value`, asking Linux for transparent huge pages
// first: faulting in fresh 4 KiB pages costs more than a pass over the buffer.
void assign_buffer(std::vector<std::uint8_t>& buffer, std::size_t n, std::uint8_t value = 0);

// ---- run-length connected components (components.cpp) ----

// Maximal runs of voxels along axis 0, row by row (row = j + n1 * k).
struct Runs {
  // rows + 1 entries: the runs of row r are [row_begin[r], row_begin[r + 1])
  std::vector<std::uint32_t> row_begin;
  std::vector<std::int32_t> begin, end;  // [begin, end) along axis 0
  std::size_t size() const { return begin.size(); }
};
// Runs of the voxels with mask != 0 (foreground) or mask == 0 (background).
Runs extract_runs(const std::vector<std::uint8_t>& mask, const Grid& grid, bool foreground,
                  int threads);

// 6-connected components of the runs; ids are 0-based in the order of each component's first
// run, so the labelling does not depend on the thread count.
struct Labelling {
  std::vector<std::uint32_t> of_run;
  std::uint32_t count = 0;
};
Labelling connect_runs(const Runs& runs, const Grid& grid);

struct ComponentStats {
  std::int64_t voxels = 0;
  Index3 first{0, 0, 0}, last{0, 0, 0};  // index bounding box in the grid, inclusive
  double min_z = 0, max_z = 0;           // LPS mm over voxel centres
};
std::vector<ComponentStats> component_stats(const Runs& runs, const Labelling& labels,
                                            const Grid& grid, const Frame& frame);

// out[v] = value[component of v] for every run voxel whose value is non-zero. `out` covers
// `target`, a box inside `grid` (the runs are clipped to it), or `grid` itself when null.
void paint_runs(const Runs& runs, const Labelling& labels, const std::vector<std::uint8_t>& value,
                const Grid& grid, std::vector<std::uint8_t>& out, int threads,
                const Grid* target = nullptr);

// ---- cavities and distances (fill_cavities.cpp, distance_transform.cpp) ----

// Sets to `value` every background voxel (mask == 0) whose 6-connected background component
// touches no exterior face and, when `within` is given, lies wholly within it (within != 0):
// marrow, trabecular spots below the threshold, closed pores. Returns the voxels filled.
std::int64_t fill_cavities(std::vector<std::uint8_t>& mask, const Grid& grid, const Faces& exterior,
                           std::uint8_t value, int threads,
                           const std::vector<std::uint8_t>* within = nullptr);

// Squared Euclidean distance (mm^2) from each voxel to the nearest voxel with mask == 0;
// +infinity where the box holds none. Voxels outside the box are not counted as background.
std::vector<float> squared_distance_to_background(const std::vector<std::uint8_t>& mask,
                                                  const Grid& grid, const Eigen::Vector3d& spacing,
                                                  int threads);

// ---- volume scan and the side's bone box (volume_scan.cpp) ----

struct VolumeScan {
  std::int64_t bone_voxels = 0;
  Index3 bone_first{0, 0, 0}, bone_last{0, 0, 0};      // CT index bounding box of bone
  double x0 = 0;                                       // LPS x of histogram bin 0 (1 mm bins)
  std::vector<std::int64_t> bone_x, body_x;            // histograms of bone / body (> -500 HU) x
  double body_on_low_face = 0, body_on_high_face = 0;  // body fraction of the two lateral faces
};
VolumeScan scan_volume(const Context& ctx);

// The LPS x of the body's midline when the field of view shows both hips, else nothing.
std::optional<double> estimate_midline(const VolumeScan& scan);

// Bone voxels kept where sign * (x - x_cut) < 0 (a half-space of the patient).
struct SideCut {
  double x_cut = 0;
  double sign = 1;
};
struct BoneBox {
  Grid grid;                       // the kept bone's bounding box padded by one voxel
  std::vector<std::uint8_t> mask;  // 1 bone
  std::int64_t voxels = 0;
};
BoneBox extract_bone_box(const Context& ctx, const VolumeScan& scan,
                         const std::optional<SideCut>& cut);

// ---- femoral head check (head_check.cpp) ----

struct HeadCheck {
  bool ok = false;
  std::string why;                  // what failed, for the error message
  std::string summary;              // the fit, for the log
  Eigen::Vector3d center{0, 0, 0};  // LPS mm
  double radius_mm = 0;
  double rms_mm = 0;
  double femur_fraction = 0;  // of the ball of 0.8 r about the centre
  double shaft_x = 0;         // mean LPS x of the femur's lowest 15 mm
  double femur_max_x = 0, femur_min_x = 0;
};
// Does the femur (label 2) have a rounded head facing the pelvis (label 1)?
HeadCheck check_femoral_head(const Context& ctx, const Grid& grid,
                             const std::vector<std::uint8_t>& labels);

// ---- labelling a bone box (label_box.cpp) ----

struct Attempt {
  bool ok = false;
  std::string why;  // why not, for the error message
  Grid grid;
  std::vector<std::uint8_t> labels;  // 0 / 1 pelvis / 2 femur on grid
  HeadCheck head;
  std::vector<std::int64_t> sizes;  // the sizeable bone components, largest first
  std::string method = "components";  // or "graph_cut": how pelvis and femur were told apart
  double cut_r_out_mm = 0;            // graph_cut: where the pelvis seed began
};
// Pelvis and femur in the box's bone: two components, the femur reaching (nearly) lowest and
// the pelvis higher, or one component split across the joint by cut_across_joint; a candidate
// counts only where check_femoral_head finds the femoral head.
Attempt label_box(const Context& ctx, const BoneBox& box);

// ---- sphere votes (sphere_votes.cpp) ----
// The Hough transform for spheres that both femoral-head searches run: the pelvis/femur split
// (find_head_candidates) and the pelvic landmark search (sphere_vote_peaks). Edge voxels vote
// for the centres their HU gradient points at; the callers choose the edges, the cells and the
// radii, and score and test the votes themselves.

// How the HU gradient at a voxel is estimated.
enum class GradientStencil {
  central_difference,  // the two neighbours along each axis, one-sided on the CT's border
  sobel,  // differences averaged over the 3 x 3 neighbours across each axis (weights 1 2 1):
          // steadier on noise and slice steps; not on the CT's border
};
struct EdgeSearch {
  GradientStencil stencil = GradientStencil::central_difference;
  double min_gradient_hu_per_mm = 0;  // flatter voxels are no edge
  // Only voxels of the region with a 6-neighbour outside it (and not on the grid's faces).
  bool boundary_only = false;
};
using EdgePointFn =
    std::function<void(const Eigen::Vector3d& lps_mm, const Eigen::Vector3d& toward_brighter)>;
// Calls fn(voxel centre, unit HU gradient) for each voxel of `region` (non-zero, on `grid`)
// where the gradient is at least search.min_gradient_hu_per_mm, in index order. With the Sobel
// stencil, voxels on the CT's border are passed over.
void for_each_edge_point(const HuVolume& ct, const Grid& grid,
                         const std::vector<std::uint8_t>& region, const EdgeSearch& search,
                         const EdgePointFn& fn);

// Cubic vote cells aligned with LPS: cell (a, b, c) spans origin_mm + cell_mm * ([a, a + 1],
// [b, b + 1], [c, c + 1]) and is stored at cells.index(a, b, c).
struct VoteGrid {
  Eigen::Vector3d origin_mm{0, 0, 0};
  double cell_mm = 1;
  Grid cells;  // cells.lo is unused
  // The cells over the LPS box [lo_mm, hi_mm], and pad_cells more on every side.
  static VoteGrid covering(const Eigen::Vector3d& lo_mm, const Eigen::Vector3d& hi_mm,
                           double cell_mm, int pad_cells);
  Eigen::Vector3d centre_of(const Index3& cell) const {
    return origin_mm + cell_mm * Eigen::Vector3d(static_cast<double>(cell[0]) + 0.5,
                                                 static_cast<double>(cell[1]) + 0.5,
                                                 static_cast<double>(cell[2]) + 0.5);
  }
};

// The radii voted for, min_mm, min_mm + step_mm, ... up to max_mm; radius bin b holds those in
// [min_mm + b bin_mm, min_mm + (b + 1) bin_mm), so an infinite bin_mm keeps them all in one.
struct VoteRadii {
  double min_mm = 0, max_mm = 0, step_mm = 1;
  double bin_mm = std::numeric_limits<double>::infinity();
};
// Vote counts per radius bin and cell; a float holds a count exactly (below 2^24), so sums of
// them do not depend on their order.
struct SphereVotes {
  SphereVotes(const VoteGrid& grid, const VoteRadii& radii);
  // The votes of an edge point at every radius r: convex at edge_mm + r u, concave at
  // edge_mm - r u (u: the unit gradient toward brighter HU). Votes off the grid are dropped.
  void cast(const Eigen::Vector3d& edge_mm, const Eigen::Vector3d& toward_brighter);

  VoteGrid grid;
  std::vector<double> radii_mm;
  std::vector<std::size_t> bin_of_radius;
  std::vector<std::vector<float>> convex, concave;  // [radius bin][cell]
};

// 3 x 3 x 3 box sums of values on n cells (stored like a Grid's), clipped at the faces: a
// centre between cells still scores its full vote.
std::vector<float> box_sum_3x3x3(const std::vector<float>& values, const Index3& n);

// Where a local maximum is tied with a neighbour.
enum class PlateauRule {
  every_cell,    // each tied cell is a maximum
  lowest_index,  // the tie goes to the lower index, so a plateau gives one maximum
};
// The cells of `values` (on n cells, not on the faces) of at least `at_least` and no smaller
// than any of their 26 neighbours, in index order.
std::vector<Index3> local_maxima(const std::vector<float>& values, const Index3& n,
                                 double at_least, PlateauRule plateau);

// `count` directions spread evenly over the sphere (a Fibonacci lattice), from +z to -z.
std::vector<Eigen::Vector3d> fibonacci_directions(int count);

// ---- splitting a joined pelvis-femur component ----

// The femoral head radius range the search covers (adult heads are 19-30 mm).
inline constexpr double head_radius_min_mm = 16.0;
inline constexpr double head_radius_max_mm = 32.0;

// A femoral head candidate (head_hough.cpp).
struct SphereCandidate {
  Eigen::Vector3d center{0, 0, 0};  // LPS mm
  double radius_mm = 0;
  double score = 0;  // Hough votes at the centre
};
// Up to `max_candidates` femoral heads in `filled` (a component with its cavities filled, 0/1
// on `grid`), best first: centres voted for by both convex and concave bone edges of the CT in
// and around it, lying in it, each refined by a sphere fit to its convex edges.
std::vector<SphereCandidate> find_head_candidates(const Context& ctx, const Grid& grid,
                                                  const std::vector<std::uint8_t>& filled,
                                                  int max_candidates);

// Dark-plate sheetness in [0, 1] of an isotropic image (`hu` on n voxels of spacing_mm, index
// i + n0 (j + n1 k)): high inside a dark sheet between two bright ones, such as a joint space
// (sheetness.cpp, ITK's Hessian).
std::vector<float> dark_sheetness(const std::vector<float>& hu, const Index3& n, double spacing_mm,
                                  const std::vector<double>& sigmas_mm, int threads);

struct JointCut {
  bool ok = false;
  std::string why;                   // why not, for the error message
  std::vector<std::uint8_t> labels;  // 0 / pelvis / femur on the grid; 0 where left to grow
  double r_out_mm = 0;               // the pelvis seed lay beyond this distance from the centre
  double flow = 0;                   // the cut's cost (mm^2, weighted)
  double cut_area_mm2 = 0;           // the area of the faces between femur and pelvis
  double open_fraction = 0;          // the share of it through a dark plate or no bone
};
// Labels pelvis and femur of `component` around `head` by a minimum cut across its joint
// space (joint_cut.cpp). lateral_x: +1 or -1, the LPS x sign of the patient's lateral side.
JointCut cut_across_joint(const Context& ctx, const Grid& grid,
                          const std::vector<std::uint8_t>& component,
                          const std::vector<std::uint8_t>& filled, const SphereCandidate& head,
                          double lateral_x);

// Grows labels (non-zero seeds) over the domain voxels, 6-neighbour steps, brightest first: a
// marker watershed of the HU, so each voxel gets the label of the seed it is joined to by the
// brightest path, and where two labels meet across a valley (a joint space fused by the blur)
// the border runs along its bottom. Ties go to the seed reached first in index order.
void grow_labels(const Context& ctx, const Grid& grid, const std::vector<std::uint8_t>& domain,
                 std::vector<std::uint8_t>& labels);

}  // namespace coxa::seg
