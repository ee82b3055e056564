// The robust optimum (docs/physics.md, "robust optimum"): for each grid pose the worst objective
// (peak pressure) over the grid poses a surgeon could reach by mistake when aiming at it, an
// ellipsoidal neighbourhood sum_i (d_i / r_i)^2 <= 1 with r = robust_deg on rotation axes and
// robust_mm on translation axes; the robust optimum is the admissible pose whose worst case is
// lowest. Pure functions over flat row-major arrays (first axis slowest) of an N-D grid
// described by its extents, steps and axis kinds, so nothing here knows the axis names.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace coxa {

enum class AxisKind : std::uint8_t { rotation_deg, translation_mm };

// The shape of an N-D pose grid: axis i has extent[i] values step[i] apart (deg or mm by kind).
struct GridShape {
  std::vector<std::size_t> extent;
  std::vector<double> step;
  std::vector<AxisKind> kind;
  std::size_t poses() const;  // the product of the extents (1 for no axes)
};

// The radius of surgical error: robust_deg on every rotation axis, robust_mm on every
// translation axis (0 = no error on that kind of axis).
struct RobustRadius {
  double deg = 4.0;  // Murphy et al. 2016: mean 3.7 deg fragment positioning error with tracking
  double mm = 2.0;   // Grupp et al. 2020: mean 2.2-2.5 mm fragment translation error (cadavers)
};

// The integer offsets (axis-major, n_axes numbers per offset, the zero offset included) of the
// grid poses inside the ellipsoid around a pose: sum_i (k_i step_i / r_i)^2 <= 1 (+1e-9, so a
// pose exactly on the radius counts). Axes of extent 1 are not swept and take no offset; an axis
// whose radius is 0 takes none either. Throws ConfigError for a negative radius or a step <= 0.
std::vector<int> neighbourhood_offsets(const GridShape& shape, const RobustRadius& radius);

// True when grid poses a and b (multi-indices) are within each other's neighbourhood: the
// definition above, written out directly (what the tests check the offset list against).
bool within_radius(const GridShape& shape, const RobustRadius& radius,
                   const std::vector<std::size_t>& a, const std::vector<std::size_t>& b);

// The multi-index of a flat row-major index.
std::vector<std::size_t> unflatten(const GridShape& shape, std::size_t flat);

struct RobustMap {
  // Per pose: the largest objective over its in-grid neighbours (itself included); +inf when a
  // neighbour failed or is NaN (its worst case is unknown, so it cannot be shown robust).
  std::vector<double> worst_mpa;
  // 1 where the whole neighbourhood lies inside the grid. A pose whose neighbourhood the grid's
  // edge cuts has an unknown worst case (worst_mpa is then only a lower bound) and is not
  // eligible for the robust optimum.
  std::vector<std::uint8_t> eligible;
  std::size_t neighbours = 0;  // poses in a full neighbourhood (itself included)
};

// objective and status are flat (shape.poses()); status 0 = ok (SolveStatus::ok). threads: how
// many threads share the lines (0: every core); the map is the same to the bit for any count.
RobustMap robust_worst_case(const GridShape& shape, const RobustRadius& radius,
                            const std::vector<double>& objective,
                            const std::vector<std::int32_t>& status, int threads = 0);

struct RobustOptimum {
  bool found = false;        // false: no admissible eligible pose has a finite worst case
  std::size_t index = 0;     // flat pose index
  double worst_peak_pressure_mpa = 0;  // its worst case over the neighbourhood
  double peak_pressure_mpa = 0;        // its own peak
  std::size_t candidates = 0;     // admissible, eligible poses with a finite worst case
  std::size_t edge_excluded = 0;  // admissible ok poses whose neighbourhood the grid's edge cuts
  std::size_t unknown_excluded = 0;  // admissible eligible poses with a failed/NaN neighbour
  std::size_t neighbours = 0;
};

// The admissible pose (admissible: nullptr = every pose; else flat, 1 = admissible) whose
// own status is ok, whose neighbourhood lies in the grid and whose worst case is lowest; ties go
// to the lowest flat index.
RobustOptimum find_robust_optimum(const RobustMap& map, const std::vector<double>& objective,
                                  const std::vector<std::int32_t>& status,
                                  const std::vector<std::uint8_t>* admissible);

}  // namespace coxa
