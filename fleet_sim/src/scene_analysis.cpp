#include "comap/sim/scene_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>

#include "comap/core/result.hpp"

namespace comap::sim {

GridMap<std::uint8_t> rasterize(const std::vector<Box>& boxes, const GridGeometry& grid, double z_lo, double z_hi) {
  GridMap<std::uint8_t> out(grid, 0);
  // A box touching a cell only along its border does not cover it.
  constexpr double kEps = 1e-6;
  for (const Box& b : boxes) {
    if (!(b.max_z > z_lo && b.min_z < z_hi)) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor((b.min_x - grid.origin.x) / grid.resolution + kEps)));
    const int y0 = std::max(0, static_cast<int>(std::floor((b.min_y - grid.origin.y) / grid.resolution + kEps)));
    const int x1 = std::min(grid.width - 1, static_cast<int>(std::ceil((b.max_x - grid.origin.x) / grid.resolution - kEps)) - 1);
    const int y1 = std::min(grid.height - 1, static_cast<int>(std::ceil((b.max_y - grid.origin.y) / grid.resolution - kEps)) - 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) out(x, y) = 1;
  }
  return out;
}

GridMap<std::uint8_t> body_free_centres(const GridMap<std::uint8_t>& blocked, double radius) {
  const std::vector<Cell> stencil = disc_stencil(radius, blocked.resolution());
  GridMap<std::uint8_t> free(blocked.geometry(), 1);
  const int w = blocked.width(), h = blocked.height();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!blocked(x, y)) continue;
      for (const Cell& s : stencil) {
        const int cx = x + s.x, cy = y + s.y;
        if (cx >= 0 && cy >= 0 && cx < w && cy < h) free(cx, cy) = 0;
      }
    }
  // The grid's border counts as blocked: nothing is known past it.
  for (int x = 0; x < w; ++x) free(x, 0) = free(x, h - 1) = 0;
  for (int y = 0; y < h; ++y) free(0, y) = free(w - 1, y) = 0;
  return free;
}

GridMap<std::uint8_t> largest_component(const GridMap<std::uint8_t>& mask) {
  const auto& g = mask.geometry();
  std::vector<int> label(g.cell_count(), -1);
  std::vector<std::size_t> sizes;
  std::vector<std::size_t> stack;
  for (std::size_t start = 0; start < g.cell_count(); ++start) {
    if (!mask.data()[start] || label[start] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    std::size_t size = 0;
    stack.push_back(start);
    label[start] = id;
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      ++size;
      const Cell c = g.cell_of_index(i);
      const Cell nbrs[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
      for (const Cell& n : nbrs) {
        if (!g.contains(n)) continue;
        const std::size_t j = g.index(n);
        if (mask.data()[j] && label[j] < 0) {
          label[j] = id;
          stack.push_back(j);
        }
      }
    }
    sizes.push_back(size);
  }
  GridMap<std::uint8_t> out(g, 0);
  if (sizes.empty()) return out;
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  for (std::size_t i = 0; i < label.size(); ++i) out.data()[i] = label[i] == best;
  return out;
}

std::vector<double> path_distances(const GridMap<std::uint8_t>& seeds, const GridMap<std::uint8_t>& blocked,
                                   double max_distance) {
  const auto& g = seeds.geometry();
  std::vector<double> dist(g.cell_count(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    if (seeds.data()[i] && !blocked.data()[i]) {
      dist[i] = 0;
      open.push({0.0, i});
    }
  const double res = g.resolution;
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > dist[i]) continue;
    const Cell c = g.cell_of_index(i);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const Cell n{c.x + dx, c.y + dy};
        if (!g.contains(n)) continue;
        const std::size_t j = g.index(n);
        if (blocked.data()[j]) continue;
        const double nd = d + res * ((dx && dy) ? std::numbers::sqrt2 : 1.0);
        if (nd <= max_distance + 1e-9 && nd < dist[j]) {
          dist[j] = nd;
          open.push({nd, j});
        }
      }
  }
  return dist;
}

GridMap<std::uint8_t> grow_through_free(const GridMap<std::uint8_t>& seeds, const GridMap<std::uint8_t>& blocked,
                                        double max_distance) {
  const auto dist = path_distances(seeds, blocked, max_distance);
  GridMap<std::uint8_t> out(seeds.geometry(), 0);
  for (std::size_t i = 0; i < dist.size(); ++i) out.data()[i] = std::isfinite(dist[i]);
  return out;
}

std::size_t count_nonzero(const GridMap<std::uint8_t>& m) {
  return static_cast<std::size_t>(std::count_if(m.data().begin(), m.data().end(), [](auto v) { return v != 0; }));
}

void compute_ground_truth(Scene& scene, const RobotConfig& robot, const MappingConfig& mapping,
                          const GroundTruthOptions& options) {
  const auto body_blocked = rasterize(scene.boxes, scene.grid, 0.0, robot.height_m);
  const auto obstacles =
      rasterize(scene.boxes, scene.grid, mapping.floor_offset_m, robot.height_m + mapping.head_offset_m);
  scene.spawn_region = largest_component(body_free_centres(body_blocked, robot.radius_m));
  scene.explorable = grow_through_free(scene.spawn_region, obstacles, options.view_margin_m);
  scene.explorable_area_m2 = count_nonzero(scene.explorable) * scene.grid.cell_area();
}

Scene scene_from_boxes(std::string name, std::vector<Box> boxes, const RobotConfig& robot,
                       const MappingConfig& mapping, double res, int margin) {
  if (boxes.empty()) throw Exception(ErrorCode::kInvalidArgument, "scene '" + name + "': no boxes");
  double x0 = boxes[0].min_x, y0 = boxes[0].min_y, x1 = boxes[0].max_x, y1 = boxes[0].max_y;
  for (const Box& b : boxes) {
    if (!(b.max_x > b.min_x && b.max_y > b.min_y && b.max_z > b.min_z))
      throw Exception(ErrorCode::kInvalidArgument, "scene '" + name + "': a box has a negative or zero size");
    x0 = std::min(x0, b.min_x), y0 = std::min(y0, b.min_y), x1 = std::max(x1, b.max_x), y1 = std::max(y1, b.max_y);
  }
  const int cx0 = static_cast<int>(std::floor(x0 / res + 1e-9)) - margin;
  const int cy0 = static_cast<int>(std::floor(y0 / res + 1e-9)) - margin;
  const int cx1 = static_cast<int>(std::ceil(x1 / res - 1e-9)) + margin;
  const int cy1 = static_cast<int>(std::ceil(y1 / res - 1e-9)) + margin;
  Scene scene;
  scene.name = std::move(name);
  scene.boxes = std::move(boxes);
  scene.grid = GridGeometry{cx1 - cx0, cy1 - cy0, res, {cx0 * res, cy0 * res}};
  compute_ground_truth(scene, robot, mapping);
  return scene;
}

}  // namespace comap::sim
