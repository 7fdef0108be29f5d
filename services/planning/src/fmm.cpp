#include "comap/planning/fmm.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <opencv2/imgproc.hpp>

#include "comap/core/result.hpp"

namespace comap::planning {
namespace {

constexpr std::int32_t kClosed = -1;   // key of a frozen or blocked cell
constexpr std::int32_t kUnqueued = std::numeric_limits<std::int32_t>::max();
constexpr float kBucketWidth = 0.25f;  // cells
constexpr int kRing = 16;              // buckets alive at once: keys run at most one cell ahead of the front
constexpr int kPad = 2;                // blocked border cells: the second-order stencil reaches two cells out

// One axis of the upwind stencil at a cell: its nearer frozen neighbour v1
// (the smaller of the two sides) and, on the same side, the one beyond it, v2.
// Where v2 is frozen and no larger, the second-order one-sided difference
// (3 T - 4 v1 + v2) / 2 replaces T - v1: in the quadratic that is weight 9/4
// on (T - (4 v1 - v2) / 3)^2. Unfrozen cells read kUnreachable.
struct Axis {
  float weight, value, step;  // step: the one-axis answer's distance past value, 1 / sqrt(weight)
};
template <class Node>
inline Axis axis(const Node* node, std::size_t j, std::ptrdiff_t step) {
  const float lo = node[j - step].value, hi = node[j + step].value;
  const bool low_side = lo <= hi;
  const float v1 = low_side ? lo : hi;
  const float v2 = node[low_side ? j - 2 * step : j + 2 * step].value;
  const bool second = (v2 <= v1) & (v2 < kUnreachable);
  return {second ? 2.25f : 1.0f, second ? (4.0f * v1 - v2) * (1.0f / 3.0f) : v1, second ? 2.0f / 3.0f : 1.0f};
}

// The upwind solution T of  sum over axes of weight (T - value)^2 = 1.
// Where the larger axis is not upwind of the one-axis answer, the one-axis
// answer stands (the usual causality condition). Written without branches:
// which case holds is data-dependent and unpredictable.
inline float solve_quadratic(Axis a, Axis b) {
  const bool a_low = a.value <= b.value;
  const float lo = a_low ? a.value : b.value, hi = a_low ? b.value : a.value;
  const float one_axis = lo + (a_low ? a.step : b.step);
  const float sum = a.weight + b.weight, mean = a.weight * a.value + b.weight * b.value;
  const float c = a.weight * a.value * a.value + b.weight * b.value * b.value - 1.0f;
  const float both = (mean + std::sqrt(std::max(0.0f, mean * mean - sum * c))) / sum;  // NaN-free: max(0, NaN) is 0
  return one_axis <= hi ? one_axis : both;
}

}  // namespace

void FastMarching::solve(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources, GridMap<float>& out,
                         float max_distance_m) {
  march(passable, sources, out, max_distance_m, nullptr);
}

bool FastMarching::solve_until(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources,
                               const std::vector<Cell>& targets, GridMap<float>& out) {
  return march(passable, sources, out, kUnreachable, &targets);
}

bool FastMarching::march(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources, GridMap<float>& out,
                         float max_distance_m, const std::vector<Cell>* targets) {
  const auto& g = passable.geometry();
  const std::uint8_t* pass = passable.data().data();
  // March only over the bounding box of the passable cells (and the sources):
  // on a map that is mostly unknown or outside the building, most cells
  // never take part.
  int x0 = g.width, x1 = -1, y0 = g.height, y1 = -1;
  for (int y = 0; y < g.height; ++y) {
    const std::uint8_t* row = pass + static_cast<std::size_t>(y) * g.width;
    std::uint8_t any = 0;  // an OR over the row (vectorised) skips empty rows fast
    for (int x = 0; x < g.width; ++x) any |= row[x];
    if (!any) continue;
    const std::uint8_t* first = std::find_if(row, row + g.width, [](std::uint8_t v) { return v != 0; });
    const std::uint8_t* last = std::find_if(std::make_reverse_iterator(row + g.width), std::make_reverse_iterator(row),
                                            [](std::uint8_t v) { return v != 0; }).base() - 1;
    x0 = std::min(x0, static_cast<int>(first - row)), x1 = std::max(x1, static_cast<int>(last - row));
    y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  for (const Cell& s : sources)
    if (g.contains(s)) x0 = std::min(x0, s.x), x1 = std::max(x1, s.x), y0 = std::min(y0, s.y), y1 = std::max(y1, s.y);
  if (out.geometry() != g) out = GridMap<float>(g, kUnreachable);
  else out.fill(kUnreachable);
  if (x1 < 0) return true;  // nothing passable and no source

  // One array carries the whole state, a cell's two words side by side (a
  // stencil reads a neighbour's value where the queue reads its key): value
  // is the frozen distance (kUnreachable until frozen, and on blocked
  // cells), all the stencils read; key is the bucket a cell waits in
  // (kUnqueued before it is queued, kClosed once it is frozen or where it is
  // blocked).
  const int w = x1 - x0 + 1, h = y1 - y0 + 1, pw = w + 2 * kPad;
  const std::size_t n = static_cast<std::size_t>(pw) * (h + 2 * kPad);
  nodes_.assign(n, Node{kUnreachable, kClosed});
  for (int y = 0; y < h; ++y) {
    Node* row = nodes_.data() + static_cast<std::size_t>(y + kPad) * pw + kPad;
    const std::uint8_t* src = pass + static_cast<std::size_t>(y + y0) * g.width + x0;
    for (int x = 0; x < w; ++x) row[x].key = src[x] ? kUnqueued : kClosed;
  }
  buckets_.resize(kRing);
  for (auto& b : buckets_) b.size = 0;
  const float max_cells = std::isfinite(max_distance_m) ? max_distance_m / static_cast<float>(g.resolution) : kUnreachable;

  Node* const node = nodes_.data();
  std::int32_t base = 0;  // bucket number of the ring's current slot

  // The queue's order: a cell waits in the bucket of "its least frozen
  // neighbour's distance plus one cell", and its distance is solved once,
  // when its bucket comes, from the neighbours frozen by then. That key
  // bounds the distance from above (it is the one-axis answer's bound) and
  // runs ahead of it by about the same amount along a front, so neighbours
  // still freeze in the order of their distances while every cell is solved
  // once instead of at each neighbour's freezing. A cell already waiting in
  // a bucket no later stays there; kClosed (-1) is below every bucket and
  // kUnqueued above, so one comparison covers all three cases.
  auto queue = [&](std::size_t j, std::int32_t k) __attribute__((always_inline)) {
    if (node[j].key <= k) return;
    node[j].key = k;
    Bucket& b = buckets_[static_cast<std::size_t>(k & (kRing - 1))];
    if (b.size == b.slots.size()) b.slots.resize(std::max<std::size_t>(64, 2 * b.size));
    b.slots[b.size++] = static_cast<std::uint32_t>(j);
  };
  auto freeze = [&](std::size_t i, float v) __attribute__((always_inline)) {
    node[i].key = kClosed;
    node[i].value = v;
    const std::int32_t k = std::max(base, static_cast<std::int32_t>(std::min(v + 1.0f, 1e8f) * (1.0f / kBucketWidth)));
    queue(i + 1, k);
    queue(i - 1, k);
    queue(i + pw, k);
    queue(i - pw, k);
  };

  std::vector<std::size_t> seeds;
  for (const Cell& s : sources) {
    if (!g.contains(s)) continue;
    const std::size_t i = static_cast<std::size_t>(s.y - y0 + kPad) * pw + s.x - x0 + kPad;
    if (node[i].value == 0.0f) continue;  // listed twice
    node[i] = Node{0.0f, kClosed};
    seeds.push_back(i);
  }
  // The targets still to freeze: open cells of the box not yet frozen (the
  // sources are). A blocked target is never frozen, so it is not waited for.
  std::size_t waiting = 0;
  if (targets) {
    target_.assign(n, 0);
    for (const Cell& t : *targets) {
      if (t.x < x0 || t.x > x1 || t.y < y0 || t.y > y1) continue;
      const std::size_t i = static_cast<std::size_t>(t.y - y0 + kPad) * pw + t.x - x0 + kPad;
      if (node[i].key == kClosed || target_[i]) continue;
      target_[i] = 1;
      ++waiting;
    }
    if (waiting == 0) {
      write_out(out, x0, y0, w, h, pw, max_distance_m);
      return false;
    }
  }
  for (const std::size_t i : seeds) freeze(i, 0.0f);

  // Freeze bucket by bucket; within a bucket, in the order cells arrived.
  // Keys run up to one cell ahead of distances, hence the limit's extra cell.
  for (int empty = 0; empty < kRing; ++base) {
    Bucket& bucket = buckets_[static_cast<std::size_t>(base & (kRing - 1))];
    if (bucket.size == 0) {
      ++empty;
      continue;
    }
    empty = 0;
    if (static_cast<float>(base) * kBucketWidth > max_cells + 1.0f) break;
    for (std::size_t q = 0; q < bucket.size; ++q) {
      const std::size_t i = bucket.slots[q];
      if (node[i].key == kClosed) continue;  // frozen through an earlier entry
      freeze(i, solve_quadratic(axis(node, i, 1), axis(node, i, pw)));
      // Stopping here changes no frozen value: each was computed from cells
      // frozen before it, and the rest of the march only freezes others.
      if (waiting && target_[i] && --waiting == 0) {
        write_out(out, x0, y0, w, h, pw, max_distance_m);
        return false;
      }
    }
    bucket.size = 0;
  }

  write_out(out, x0, y0, w, h, pw, max_distance_m);
  return true;
}

void FastMarching::write_out(GridMap<float>& out, int x0, int y0, int w, int h, int pw, float max_distance_m) const {
  const auto& g = out.geometry();
  float* o = out.data().data();
  const float res = static_cast<float>(g.resolution);
  for (int y = 0; y < h; ++y) {
    const Node* src = nodes_.data() + static_cast<std::size_t>(y + kPad) * pw + kPad;
    float* dst = o + static_cast<std::size_t>(y + y0) * g.width + x0;
    for (int x = 0; x < w; ++x) dst[x] = src[x].value * res;  // unreached and blocked stay infinite
  }
  if (std::isfinite(max_distance_m)) {  // in the box only: outside it every cell reads kUnreachable already
    const float max_m = max_distance_m / res * res * 1.0001f;  // the second-order update's rounding stays inside
    for (int y = 0; y < h; ++y) {
      float* row = o + static_cast<std::size_t>(y + y0) * g.width + x0;
      for (int x = 0; x < w; ++x)
        if (row[x] > max_m) row[x] = kUnreachable;
    }
  }
}

GridMap<std::uint8_t> passable_cells(const OccupancyMap& map, const PassableOptions& options) {
  const auto& g = map.geometry();
  const cv::Mat occ(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(map.occupied().data().data()));
  // Cells from which a disc of the robot's radius would touch an occupied cell.
  const std::vector<Cell> stencil = disc_stencil(options.robot_radius_m, g.resolution);
  int r = 0;
  for (const Cell& c : stencil) r = std::max({r, std::abs(c.x), std::abs(c.y)});
  cv::Mat kernel(2 * r + 1, 2 * r + 1, CV_8UC1, cv::Scalar(0));
  for (const Cell& c : stencil) kernel.at<std::uint8_t>(c.y + r, c.x + r) = 1;
  cv::Mat blocked;
  cv::dilate(occ, blocked, kernel);
  GridMap<std::uint8_t> out(g, 0);
  const std::uint8_t* explored = map.explored().data().data();
  std::uint8_t* o = out.data().data();
  const std::uint8_t* b = blocked.ptr<std::uint8_t>(0);
  for (std::size_t i = 0; i < g.cell_count(); ++i) o[i] = !b[i] && (options.unknown_passable || explored[i]);
  return out;
}

double obstacle_distance_at(const OccupancyMap& map, Cell c, double cap_cells) {
  const auto& g = map.geometry();
  const int reach = static_cast<int>(std::ceil(cap_cells));
  double d2 = cap_cells * cap_cells;
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx) {
      const Cell o{c.x + dx, c.y + dy};
      if (g.contains(o) && map.occupied()[o]) d2 = std::min(d2, static_cast<double>(dx * dx + dy * dy));
    }
  return std::sqrt(d2);
}

GridMap<float> obstacle_distance_cells(const OccupancyMap& map, float cap_cells) {
  const auto& g = map.geometry();
  GridMap<float> out(g, cap_cells);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) out(x, y) = static_cast<float>(obstacle_distance_at(map, {x, y}, cap_cells));
  return out;
}

void apply_obstacle_resistance(GridMap<float>& field, const GridMap<float>& obstacle_distance, double epsilon,
                               double tau, double lambda_o) {
  if (field.geometry() != obstacle_distance.geometry())
    throw Exception(ErrorCode::kInvalidArgument, "obstacle resistance: the field and D_o have different grids");
  float* f = field.data().data();
  const float* d = obstacle_distance.data().data();
  for (std::size_t i = 0; i < field.data().size(); ++i)
    if (std::isfinite(f[i]))
      f[i] = static_cast<float>(obstacle_resistance(f[i], d[i], epsilon, tau, lambda_o));
}

}  // namespace comap::planning
