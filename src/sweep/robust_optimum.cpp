// The robust optimum over an N-D grid (coxa/robust_optimum.hpp).
#include "coxa/robust_optimum.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <barrier>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <thread>

#include "coxa/error.hpp"
#include "sweep/parallel_for.hpp"

namespace coxa {

namespace {

constexpr double kOnRadius = 1e-9;  // a pose exactly on the radius is inside (rounding)

void check_shape(const GridShape& s) {
  if (s.step.size() != s.extent.size() || s.kind.size() != s.extent.size())
    throw ConfigError(fmt::format("robust optimum: a grid of {} extents, {} steps and {} kinds; "
                                  "expected one of each per axis",
                                  s.extent.size(), s.step.size(), s.kind.size()));
  for (std::size_t i = 0; i < s.extent.size(); ++i)
    if (!(s.step[i] > 0) && s.extent[i] > 1)
      throw ConfigError(fmt::format("robust optimum: axis {} has step {}; expected > 0", i, s.step[i]));
}

void check_radius(const RobustRadius& r) {
  if (!(r.deg >= 0) || !std::isfinite(r.deg))
    throw ConfigError(fmt::format("optimum.robust_deg = {}: expected a number of degrees >= 0", r.deg));
  if (!(r.mm >= 0) || !std::isfinite(r.mm))
    throw ConfigError(fmt::format("optimum.robust_mm = {}: expected a number of mm >= 0", r.mm));
}

double radius_of(const GridShape& s, const RobustRadius& r, std::size_t axis) {
  return s.kind[axis] == AxisKind::rotation_deg ? r.deg : r.mm;
}

// The half-width of the neighbourhood along `axis`, in grid steps (0 for an unswept axis).
int half_width(const GridShape& s, const RobustRadius& r, std::size_t axis) {
  const double rad = radius_of(s, r, axis);
  if (s.extent[axis] <= 1 || rad <= 0) return 0;
  return static_cast<int>(std::floor(rad / s.step[axis] * (1 + kOnRadius)));
}

bool is_ok(std::int32_t s) { return s == 0; }

}  // namespace

std::size_t GridShape::poses() const {
  std::size_t n = 1;
  for (std::size_t e : extent) n *= e;
  return n;
}

std::vector<std::size_t> unflatten(const GridShape& s, std::size_t flat) {
  std::vector<std::size_t> idx(s.extent.size(), 0);
  for (std::size_t i = s.extent.size(); i-- > 0;) {
    idx[i] = flat % s.extent[i];
    flat /= s.extent[i];
  }
  return idx;
}

bool within_radius(const GridShape& s, const RobustRadius& r, const std::vector<std::size_t>& a,
                   const std::vector<std::size_t>& b) {
  double sum = 0;
  for (std::size_t i = 0; i < s.extent.size(); ++i) {
    if (a[i] == b[i]) continue;
    const double rad = radius_of(s, r, i);
    if (s.extent[i] <= 1 || rad <= 0) return false;
    const double d = (static_cast<double>(a[i]) - static_cast<double>(b[i])) * s.step[i] / rad;
    sum += d * d;
  }
  return sum <= 1 + kOnRadius;
}

std::vector<int> neighbourhood_offsets(const GridShape& s, const RobustRadius& r) {
  check_shape(s);
  check_radius(r);
  const std::size_t n = s.extent.size();
  std::vector<int> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = half_width(s, r, i);
  std::vector<int> out, k(n);
  for (std::size_t i = 0; i < n; ++i) k[i] = -m[i];
  // Every integer vector of the bounding box [-m, m], the first axis slowest; keep the inside.
  while (true) {
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (k[i]) {
        const double d = k[i] * s.step[i] / radius_of(s, r, i);
        sum += d * d;
      }
    if (sum <= 1 + kOnRadius) out.insert(out.end(), k.begin(), k.end());
    std::size_t i = n;
    while (i > 0 && k[i - 1] == m[i - 1]) {
      k[i - 1] = -m[i - 1];
      --i;
    }
    if (i == 0) break;
    ++k[i - 1];
  }
  return out;
}

namespace {

// The largest of line[c - w .. c + w] (clamped to the line) for every c, by a monotonic queue:
// O(L) whatever w.
void sliding_max(const std::vector<double>& line, int w, std::vector<double>& out,
                 std::vector<std::size_t>& queue) {
  const std::size_t L = line.size();
  out.resize(L);
  queue.resize(L);
  std::size_t head = 0, tail = 0;  // queue[head, tail): indices of decreasing values
  const auto W = static_cast<std::size_t>(w);
  for (std::size_t x = 0; x < L + W; ++x) {
    if (x < L) {
      while (tail > head && line[queue[tail - 1]] <= line[x]) --tail;
      queue[tail++] = x;
    }
    if (x < W) continue;
    const std::size_t c = x - W;  // the window [c - w, c + w] ends at x (or the line's end)
    while (queue[head] + W < c) ++head;
    out[c] = line[queue[head]];
  }
}

}  // namespace

RobustMap robust_worst_case(const GridShape& s, const RobustRadius& r,
                            const std::vector<double>& objective,
                            const std::vector<std::int32_t>& status, int threads) {
  const std::size_t n_poses = s.poses(), n = s.extent.size();
  if (objective.size() != n_poses || status.size() != n_poses)
    throw ConfigError(fmt::format("robust optimum: {} objectives and {} statuses for a grid of {} "
                                  "poses; expected one of each per pose",
                                  objective.size(), status.size(), n_poses));
  const std::vector<int> offsets = neighbourhood_offsets(s, r);
  const std::size_t count = n ? offsets.size() / n : 1;
  std::vector<std::size_t> stride(n, 1);
  for (std::size_t i = n; i-- > 1;) stride[i - 1] = stride[i] * s.extent[i];
  std::vector<int> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = half_width(s, r, i);

  // Why +inf: a failed or NaN neighbour has an unknown peak, so the worst case is unknown and
  // the pose cannot be shown robust; +inf never wins and is what max() needs.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> value(n_poses);
  for (std::size_t p = 0; p < n_poses; ++p)
    value[p] = is_ok(status[p]) && std::isfinite(objective[p]) ? objective[p] : inf;

  RobustMap map;
  map.neighbours = count;
  map.eligible.assign(n_poses, 0);
  {
    std::vector<std::size_t> idx(n, 0);  // the multi-index of p, advanced with p
    for (std::size_t p = 0; p < n_poses; ++p) {
      bool inside = true;
      for (std::size_t i = 0; i < n; ++i)
        inside = inside && static_cast<int>(idx[i]) >= m[i] &&
                 static_cast<int>(idx[i]) + m[i] < static_cast<int>(s.extent[i]);
      map.eligible[p] = inside ? 1 : 0;
      for (std::size_t i = n; i-- > 0;) {
        if (++idx[i] < s.extent[i]) break;
        idx[i] = 0;
      }
    }
  }
  if (n == 0) {
    map.worst_mpa = value;
    return map;
  }

  // The neighbourhood as lines along one axis a (the widest): for fixed offsets on the other
  // axes the ellipsoid's offsets along a are one run [-w, w] (it is convex and symmetric). So the
  // worst case is, over those other-axis offsets, the maximum of a sliding maximum of
  // half-width w along a: the same values maxed as over the offset list, in
  // O(poses x other-axis offsets) instead of O(poses x offsets) (a 1,001 x 1,001 grid at 4 deg:
  // 161 lines instead of 20,000 offsets a pose). Max is exact, so the worst cases are the same.
  // Of the widest axes the last (the smallest stride): its lines are contiguous in memory.
  std::size_t a = n - 1;
  for (std::size_t i = 0; i < n; ++i)
    if (m[i] >= m[a]) a = i;
  std::map<std::vector<int>, int> lines;  // other-axis offsets (axis a's entry 0) -> w
  for (std::size_t o = 0; o < count; ++o) {
    std::vector<int> key(offsets.begin() + static_cast<std::ptrdiff_t>(o * n),
                         offsets.begin() + static_cast<std::ptrdiff_t>((o + 1) * n));
    const int k = std::abs(key[a]);
    key[a] = 0;
    int& w = lines.emplace(key, 0).first->second;
    w = std::max(w, k);
  }
  std::map<int, std::vector<std::vector<int>>> by_width;
  for (const auto& [key, w] : lines) by_width[w].push_back(key);

  const std::size_t L = s.extent[a], sa = stride[a];
  // The line bases: every pose whose index along a is 0.
  std::vector<std::size_t> bases;
  bases.reserve(n_poses / std::max<std::size_t>(L, 1));
  for (std::size_t p = 0; p < n_poses; ++p)
    if ((p / sa) % L == 0) bases.push_back(p);
  map.worst_mpa.assign(n_poses, -inf);
  std::vector<double> slid(n_poses);
  // Lines are independent within each phase, so `threads` threads each take a slice of the
  // bases: per width, every thread slides its lines, then (after a barrier: a shifted line is
  // another thread's) maxes that width's shifted lines into its own lines of the map, and a
  // second barrier guards `slid` before the next width rewrites it. Each map value takes the
  // same maxima in the same order whatever the thread count, so the result is the same to the bit.
  // Every buffer is allocated before the threads start: nothing in them throws.
  const int workers = static_cast<int>(
      std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(sweep::resolve_threads(threads)),
                                                     bases.size())));
  struct LineBuffers {  // one thread's line, its sliding maxima and the monotonic queue
    std::vector<double> line, out;
    std::vector<std::size_t> queue;
  };
  std::vector<LineBuffers> buffers(static_cast<std::size_t>(workers),
                                   LineBuffers{std::vector<double>(L), std::vector<double>(L), std::vector<std::size_t>(L)});
  std::barrier sync(workers);
  const auto work = [&](int t) {
    const std::size_t lo = bases.size() * static_cast<std::size_t>(t) / static_cast<std::size_t>(workers);
    const std::size_t hi = bases.size() * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(workers);
    auto& [line, out, queue] = buffers[static_cast<std::size_t>(t)];
    for (const auto& [w, keys] : by_width) {
      for (std::size_t j = lo; j < hi; ++j) {
        const std::size_t b = bases[j];
        for (std::size_t x = 0; x < L; ++x) line[x] = value[b + x * sa];
        sliding_max(line, w, out, queue);
        for (std::size_t x = 0; x < L; ++x) slid[b + x * sa] = out[x];
      }
      sync.arrive_and_wait();
      for (const std::vector<int>& key : keys) {
        std::ptrdiff_t delta = 0;
        for (std::size_t i = 0; i < n; ++i) delta += key[i] * static_cast<std::ptrdiff_t>(stride[i]);
        for (std::size_t j = lo; j < hi; ++j) {
          const std::size_t b = bases[j];
          bool in_grid = true;  // the line shifted by the other-axis offsets stays in the grid
          for (std::size_t i = 0; i < n && in_grid; ++i) {
            if (i == a || key[i] == 0) continue;
            const long q = static_cast<long>((b / stride[i]) % s.extent[i]) + key[i];
            in_grid = q >= 0 && q < static_cast<long>(s.extent[i]);
          }
          if (!in_grid) continue;
          const double* from = slid.data() + static_cast<std::ptrdiff_t>(b) + delta;
          double* to = map.worst_mpa.data() + b;
          for (std::size_t x = 0; x < L; ++x) to[x * sa] = std::max(to[x * sa], from[x * sa]);
        }
      }
      sync.arrive_and_wait();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(workers - 1));
  for (int t = 1; t < workers; ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& th : pool) th.join();
  return map;
}

RobustOptimum find_robust_optimum(const RobustMap& map, const std::vector<double>& objective,
                                  const std::vector<std::int32_t>& status,
                                  const std::vector<std::uint8_t>* admissible) {
  const std::size_t n = map.worst_mpa.size();
  if (objective.size() != n || status.size() != n || map.eligible.size() != n ||
      (admissible && admissible->size() != n))
    throw ConfigError(fmt::format("find_robust_optimum: per-pose arrays of {} poses do not match "
                                  "the worst-case map's {}", objective.size(), n));
  RobustOptimum best;
  best.neighbours = map.neighbours;
  for (std::size_t p = 0; p < n; ++p) {
    if (admissible && !(*admissible)[p]) continue;
    if (!is_ok(status[p]) || !std::isfinite(objective[p])) continue;
    if (!map.eligible[p]) {
      ++best.edge_excluded;
      continue;
    }
    if (!std::isfinite(map.worst_mpa[p])) {
      ++best.unknown_excluded;
      continue;
    }
    ++best.candidates;
    if (!best.found || map.worst_mpa[p] < best.worst_peak_pressure_mpa) {
      best.found = true;
      best.index = p;
      best.worst_peak_pressure_mpa = map.worst_mpa[p];
      best.peak_pressure_mpa = objective[p];
    }
  }
  return best;
}

}  // namespace coxa
