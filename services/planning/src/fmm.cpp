#include "comap/planning/fmm.hpp"

#include <algorithm>
#include <iterator>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "comap/core/result.hpp"

namespace comap::planning {
namespace {

enum : std::uint8_t { kFar = 0, kTrial = 1, kFrozen = 2, kBlocked = 3 };

constexpr float kBucketWidth = 0.25f;  // cells
constexpr int kRing = 8;               // buckets alive at once: trial values run at most sqrt(2) cells ahead

}  // namespace

namespace {

inline float quadratic(float a, float b, float spacing) {
  if (a > b) std::swap(a, b);
  const float d = b - a;
  return d >= spacing ? a + spacing : 0.5f * (a + b + std::sqrt(2.0f * spacing * spacing - d * d));
}

}  // namespace

void FastMarching::solve(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources, GridMap<float>& out,
                         float max_distance_m) {
  const auto& g = passable.geometry();
  const std::uint8_t* pass = passable.data().data();
  // March only over the bounding box of the passable cells (and the sources):
  // on a map that is mostly unknown or outside the building, most cells
  // never take part.
  int x0 = g.width, x1 = -1, y0 = g.height, y1 = -1;
  for (int y = 0; y < g.height; ++y) {
    const std::uint8_t* row = pass + static_cast<std::size_t>(y) * g.width;
    const std::uint8_t* first = std::find_if(row, row + g.width, [](std::uint8_t v) { return v != 0; });
    if (first == row + g.width) continue;
    const std::uint8_t* last = std::find_if(std::make_reverse_iterator(row + g.width), std::make_reverse_iterator(row),
                                            [](std::uint8_t v) { return v != 0; }).base() - 1;
    x0 = std::min(x0, static_cast<int>(first - row)), x1 = std::max(x1, static_cast<int>(last - row));
    y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  for (const Cell& s : sources)
    if (g.contains(s)) x0 = std::min(x0, s.x), x1 = std::max(x1, s.x), y0 = std::min(y0, s.y), y1 = std::max(y1, s.y);
  if (out.geometry() != g) out = GridMap<float>(g, kUnreachable);
  else out.fill(kUnreachable);
  if (x1 < 0) return;  // nothing passable and no source

  const int w = x1 - x0 + 1, h = y1 - y0 + 1, pw = w + 2;
  const std::size_t n = static_cast<std::size_t>(pw) * (h + 2);
  t_.assign(n, kUnreachable);
  tf_.assign(n, kUnreachable);
  state_.assign(n, kBlocked);
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = state_.data() + static_cast<std::size_t>(y + 1) * pw + 1;
    const std::uint8_t* src = pass + static_cast<std::size_t>(y + y0) * g.width + x0;
    for (int x = 0; x < w; ++x) row[x] = src[x] ? kFar : kBlocked;
  }
  buckets_.resize(kRing);
  for (auto& b : buckets_) b.clear();
  const float max_cells = std::isfinite(max_distance_m) ? max_distance_m / static_cast<float>(g.resolution) : kUnreachable;

  float* const t = t_.data();    // tentative values
  float* const tf = tf_.data();  // frozen values; kUnreachable until frozen
  std::uint8_t* const st = state_.data();
  std::int64_t base = 0;         // bucket number of the ring's current slot

  // Solves the upwind quadratic at cell j from its frozen neighbours, once on
  // the axis stencil and once on the diagonal one (spacing sqrt 2), and keeps
  // the smaller (the multi-stencil scheme of Hassouna and Farag, 2007: it
  // removes most of the first-order scheme's error along diagonals). A
  // diagonal neighbour counts only where both cells beside the diagonal are
  // open, so the front never slips between two obstacles that touch at a
  // corner. The cell is queued if it improved.
  auto update = [&](std::size_t j) __attribute__((always_inline)) {
    if (st[j] >= kFrozen) return;  // frozen or blocked
    float v = quadratic(std::min(tf[j - 1], tf[j + 1]), std::min(tf[j - pw], tf[j + pw]), 1.0f);
    const bool left = st[j - 1] != kBlocked, right = st[j + 1] != kBlocked;
    const bool down = st[j - pw] != kBlocked, up = st[j + pw] != kBlocked;
    const float d1 = std::min(left && down ? tf[j - pw - 1] : kUnreachable, right && up ? tf[j + pw + 1] : kUnreachable);
    const float d2 = std::min(right && down ? tf[j - pw + 1] : kUnreachable, left && up ? tf[j + pw - 1] : kUnreachable);
    // The diagonal solution is at least min(d1, d2) + 1: solve it only when it can win.
    if (std::min(d1, d2) + 1.0f < v) v = std::min(v, quadratic(d1, d2, std::numbers::sqrt2_v<float>));
    if (!(v < t[j])) return;
    t[j] = v;
    st[j] = kTrial;
    const std::int64_t k = std::max<std::int64_t>(base, static_cast<std::int64_t>(v * (1.0f / kBucketWidth)));
    buckets_[k & (kRing - 1)].push_back(static_cast<std::uint32_t>(j));
  };
  auto freeze = [&](std::size_t i, float v) __attribute__((always_inline)) {
    st[i] = kFrozen;
    tf[i] = v;
    // Only the axis neighbours are updated (each update reads the diagonal
    // ones too), which keeps the march at four updates a cell.
    update(i + 1);
    update(i - 1);
    update(i + pw);
    update(i - pw);
  };

  std::vector<std::size_t> seeds;
  for (const Cell& s : sources) {
    if (!g.contains(s)) continue;
    const std::size_t i = static_cast<std::size_t>(s.y - y0 + 1) * pw + s.x - x0 + 1;
    if (st[i] == kFrozen) continue;
    t[i] = tf[i] = 0.0f;
    st[i] = kFrozen;
    seeds.push_back(i);
  }
  for (const std::size_t i : seeds) freeze(i, 0.0f);

  // Freeze bucket by bucket; within a bucket, in the order cells arrived.
  for (int empty = 0; empty < kRing; ++base) {
    auto& bucket = buckets_[base & (kRing - 1)];
    if (bucket.empty()) {
      ++empty;
      continue;
    }
    empty = 0;
    if (base * kBucketWidth > max_cells) break;
    for (std::size_t q = 0; q < bucket.size(); ++q) {
      const std::size_t i = bucket[q];
      if (st[i] == kTrial) freeze(i, t[i]);  // else frozen already through an earlier entry
    }
    bucket.clear();
  }

  float* o = out.data().data();
  const float res = static_cast<float>(g.resolution);
  for (int y = 0; y < h; ++y) {
    const float* src = tf + static_cast<std::size_t>(y + 1) * pw + 1;
    float* dst = o + static_cast<std::size_t>(y + y0) * g.width + x0;
    for (int x = 0; x < w; ++x) dst[x] = src[x] * res;  // unreached stays infinite
  }
  if (std::isfinite(max_cells)) {
    const float max_m = max_cells * res;
    for (std::size_t i = 0; i < g.cell_count(); ++i)
      if (o[i] > max_m) o[i] = kUnreachable;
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

GridMap<float> obstacle_distance_cells(const OccupancyMap& map, float cap_cells) {
  const auto& g = map.geometry();
  std::vector<Cell> obstacles;
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    if (map.occupied().data()[i]) obstacles.push_back(g.cell_of_index(i));
  GridGeometry unit = g;
  unit.resolution = 1.0;  // distances in cells
  GridMap<std::uint8_t> everywhere_cells(unit, 1);
  FastMarching fm;
  GridMap<float> d = fm.solve(everywhere_cells, obstacles, cap_cells + 1.0f);
  GridMap<float> out(g, cap_cells);
  for (std::size_t i = 0; i < g.cell_count(); ++i) out.data()[i] = std::min(d.data()[i], cap_cells);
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
