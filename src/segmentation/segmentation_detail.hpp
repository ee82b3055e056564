// Internal building blocks of segment_hip: boxes of the CT grid, run-length connected
// components, cavity filling, distance transforms, the pelvis/femur split and the femoral-head
// check. Everything works on a cropped box of the CT so a 512 x 512 x 250 scan stays cheap.
#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "coxa/joint_model.hpp"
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

// Trilinear HU of the CT at an LPS point; outside the volume counts as air (-1000 HU).
double sample_hu(const HuVolume& ct, const Eigen::Vector3d& lps);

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
