#include "comap/planning/observation.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <opencv2/imgproc.hpp>
#include <string>

#include "comap/core/result.hpp"
#include "comap/planning/fmm.hpp"

namespace comap::planning {
namespace {

// The authors' node coordinate normalisation, fixed for every map size so
// that a trained network sees one scale per pooled cell.
constexpr float kNodeCentre = 60.0f, kNodeScale = 84.0f;

GridGeometry pooled_geometry(const GridGeometry& g, int pool) {
  return {(g.width + pool - 1) / pool, (g.height + pool - 1) / pool, g.resolution * pool, g.origin};
}

/// 1 in a pooled cell when any of its cells is nonzero.
GridMap<float> max_pool(const std::uint8_t* cells, const GridGeometry& g, const GridGeometry& pooled, int pool) {
  GridMap<float> out(pooled, 0.0f);
  for (int y = 0; y < g.height; ++y) {
    const std::uint8_t* row = cells + static_cast<std::size_t>(y) * g.width;
    float* dst = &out(0, y / pool);
    for (int x = 0; x < g.width; ++x)
      if (row[x]) dst[x / pool] = 1.0f;
  }
  return out;
}

std::optional<Cell> pooled_cell_of(const GridGeometry& g, Point2 p, int pool) {
  const Cell c = g.world_to_cell(p);
  if (!g.contains(c)) return std::nullopt;
  return Cell{c.x / pool, c.y / pool};
}

ObservationNode make_node(NodeKind kind, Cell cell, int frontier = -1) {
  const bool frontier_type = kind == NodeKind::kFrontier || kind == NodeKind::kHistoryGoal;
  return {kind, cell, frontier,
          {(static_cast<float>(cell.y) - kNodeCentre) / kNodeScale, (static_cast<float>(cell.x) - kNodeCentre) / kNodeScale,
           frontier_type ? 1.0f : 0.0f, frontier_type ? 0.0f : 1.0f}};
}

/// The nonzero cells of a pooled channel, row-major.
std::vector<ObservationNode> nodes_of(const GridMap<float>& channel, NodeKind kind) {
  std::vector<ObservationNode> nodes;
  for (int y = 0; y < channel.height(); ++y)
    for (int x = 0; x < channel.width(); ++x)
      if (channel(x, y) != 0.0f) nodes.push_back(make_node(kind, {x, y}));
  return nodes;
}

GridMap<float> dilated_obstacles(const OccupancyMap& map, const GridGeometry& pooled, int pool, double radius_m) {
  const auto& g = map.geometry();
  const int r = static_cast<int>(std::floor(radius_m / g.resolution + 1e-9));
  const cv::Mat occ(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(map.occupied().data().data()));
  if (r <= 0) return max_pool(occ.ptr<std::uint8_t>(0), g, pooled, pool);
  cv::Mat kernel(2 * r + 1, 2 * r + 1, CV_8UC1, cv::Scalar(0));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (dx * dx + dy * dy <= r * r) kernel.at<std::uint8_t>(dy + r, dx + r) = 1;
  cv::Mat dilated;
  cv::dilate(occ, dilated, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  return max_pool(dilated.ptr<std::uint8_t>(0), g, pooled, pool);
}

GridMap<float> pooled_explorable(const GridMap<std::uint8_t>& truth, const GridGeometry& map, const GridGeometry& pooled,
                                 int pool) {
  const auto& tg = truth.geometry();
  const double dx = (tg.origin.x - map.origin.x) / map.resolution, dy = (tg.origin.y - map.origin.y) / map.resolution;
  const int ox = static_cast<int>(std::lround(dx)), oy = static_cast<int>(std::lround(dy));
  if (std::abs(tg.resolution - map.resolution) > 1e-9 || std::abs(dx - ox) > 1e-6 || std::abs(dy - oy) > 1e-6)
    throw Exception(ErrorCode::kInvalidArgument,
                    "observation: the explorable grid (resolution " + format_number(tg.resolution) +
                        ") is not aligned with the map's cells (resolution " + format_number(map.resolution) + ")");
  GridMap<float> out(pooled, 0.0f);
  for (int y = 0; y < tg.height; ++y)
    for (int x = 0; x < tg.width; ++x) {
      const Cell m{x + ox, y + oy};
      if (truth(x, y) && map.contains(m)) out(m.x / pool, m.y / pool) = 1.0f;
    }
  return out;
}

}  // namespace

ObservationOptions ObservationOptions::from(const Config& c) {
  ObservationOptions o;
  o.obstacle_resistance = c.planning.obstacle_resistance;
  o.epsilon = c.planning.fmm_epsilon;
  o.tau = c.planning.fmm_tau;
  o.lambda_o = c.planning.fmm_lambda_o;
  o.reachable_within = static_cast<float>(c.planning.frontier_max_distance_m / o.distance_unit_m);
  return o;
}

float field_horizon_m(const ObservationOptions& o) {
  const double divisor = o.obstacle_resistance ? o.epsilon + o.tau * o.lambda_o : 1.0;
  return static_cast<float>(o.distance_cap * o.distance_unit_m * std::max(1.0, divisor));
}

void mark_trajectory(GridMap<std::uint8_t>& trajectory, Point2 from, Point2 to) {
  const auto& g = trajectory.geometry();
  const double length = (to - from).norm();
  const int samples = 1 + static_cast<int>(std::ceil(length / (0.25 * g.resolution)));
  for (int i = 0; i <= samples; ++i) {
    const double t = static_cast<double>(i) / samples;
    const Cell c = g.world_to_cell(from + t * (to - from));
    if (g.contains(c)) trajectory[c] = 1;
  }
}

Point2 Observation::goal_of(const GridGeometry& map, Cell pooled_cell) const {
  const int pool = static_cast<int>(std::lround(pooled.resolution / map.resolution));
  const Cell c{std::clamp(pooled_cell.x * pool + pool / 2, 0, map.width - 1),
               std::clamp(pooled_cell.y * pool + pool / 2, 0, map.height - 1)};
  return map.cell_center(c);
}

Observation make_observation(const PlanningInput& in, const ObservationExtras& extras, const ObservationOptions& o) {
  if (o.pool < 1) throw Exception(ErrorCode::kInvalidArgument, "observation: pool must be >= 1, got " + std::to_string(o.pool));
  const OccupancyMap& map = in.static_map;
  const GridGeometry& g = map.geometry();
  if (!extras.trajectory.data().empty() && extras.trajectory.geometry() != g)
    throw Exception(ErrorCode::kInvalidArgument, "observation: the trajectory grid (" +
                                                     std::to_string(extras.trajectory.width()) + " x " +
                                                     std::to_string(extras.trajectory.height()) +
                                                     ") does not have the map's geometry (" + std::to_string(g.width) +
                                                     " x " + std::to_string(g.height) + ")");
  if (in.robot_fields.size() != in.robots.size())
    throw Exception(ErrorCode::kInvalidArgument, "observation: " + std::to_string(in.robots.size()) + " robots but " +
                                                     std::to_string(in.robot_fields.size()) + " distance fields");
  const int pool = o.pool;
  Observation ob;
  ob.pooled = pooled_geometry(g, pool);
  const GridGeometry& pg = ob.pooled;

  ob.obstacle = dilated_obstacles(map, pg, pool, o.obstacle_dilation_m);
  ob.explored = max_pool(map.explored().data().data(), g, pg, pool);
  ob.trajectory = extras.trajectory.data().empty() ? GridMap<float>(pg, 0.0f)
                                                   : max_pool(extras.trajectory.data().data(), g, pg, pool);
  ob.explorable = extras.explorable ? pooled_explorable(*extras.explorable, g, pg, pool) : GridMap<float>(pg, 0.0f);

  // Frontier nodes by pooled cell (the first in row-major order where two share one).
  GridMap<int> frontier_of(pg, -1);
  for (std::size_t n = 0; n < in.frontiers.nodes.size(); ++n) {
    const Cell c = in.frontiers.nodes[n].cell;
    int& slot = frontier_of(c.x / pool, c.y / pool);
    if (slot < 0) slot = static_cast<int>(n);
  }
  ob.frontier = GridMap<float>(pg, 0.0f);
  for (std::size_t i = 0; i < pg.cell_count(); ++i) ob.frontier.data()[i] = frontier_of.data()[i] >= 0 ? 1.0f : 0.0f;
  ob.robots = GridMap<float>(pg, 0.0f);
  for (const RobotInput& r : in.robots) {
    const auto c = pooled_cell_of(g, r.pose.translation(), pool);
    if (!c) throw Exception(ErrorCode::kOutOfRange, "observation: robot '" + r.id.str() + "' is outside the map");
    ob.robots[*c] = 1.0f;
    ob.frontier[*c] = 1.0f;  // every robot is a candidate too: F >= 1
    ob.robot_nodes.push_back(make_node(NodeKind::kRobot, *c));
  }
  ob.history_robots = GridMap<float>(pg, 0.0f);
  auto add_history = [&](Point2 p) {
    if (const auto c = pooled_cell_of(g, p, pool); c && ob.robots[*c] == 0.0f) ob.history_robots[*c] = 1.0f;
  };
  for (const auto& positions : in.past_positions)
    for (const Point2& p : positions) add_history(p);
  for (const Point2& p : in.departed_positions) add_history(p);  // kept for robots that left
  ob.history_goals = GridMap<float>(pg, 0.0f);
  for (const Point2& p : in.past_goals)
    if (const auto c = pooled_cell_of(g, p, pool)) ob.history_goals[*c] = 1.0f;

  ob.frontier_nodes = nodes_of(ob.frontier, NodeKind::kFrontier);
  for (auto& n : ob.frontier_nodes) n.frontier = frontier_of[n.cell];
  ob.history_robot_nodes = nodes_of(ob.history_robots, NodeKind::kHistoryRobot);
  ob.history_goal_nodes = nodes_of(ob.history_goals, NodeKind::kHistoryGoal);

  // The cells the distance fields keep: frontier cells of the nodes' pooled
  // cells (a given-up node's cells drop out with it) and the robots' cells.
  std::vector<Cell> kept;
  const std::uint8_t* fc = in.frontiers.cells.data().empty() ? nullptr : in.frontiers.cells.data().data();
  if (fc)
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        if (fc[static_cast<std::size_t>(y) * g.width + x] && frontier_of(x / pool, y / pool) >= 0) kept.push_back({x, y});
  for (const RobotInput& r : in.robots) kept.push_back(g.world_to_cell(r.pose.translation()));
  // Eq. 7's divisor at each kept cell, shared by every robot's field.
  std::vector<double> divisor(kept.size(), 1.0);
  if (o.obstacle_resistance)
    for (std::size_t k = 0; k < kept.size(); ++k)
      divisor[k] = o.epsilon + std::min(o.tau, obstacle_distance_at(map, kept[k], o.tau)) * o.lambda_o;

  const std::size_t robots = in.robots.size(), frontiers = ob.frontier_nodes.size();
  ob.distances.assign(robots * frontiers, o.distance_cap);
  ob.unreachable.assign(robots * frontiers, 0);
  ob.outside_window.assign(robots * frontiers, 0);
  const double half_window_cells = 0.5 * o.window_m / pg.resolution;
  for (std::size_t r = 0; r < robots; ++r) {
    const GridMap<float>& field = in.robot_fields[r];
    GridMap<float> pooled(pg, o.distance_cap);
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const float d = field[kept[k]];
      if (!std::isfinite(d)) continue;
      const float v = static_cast<float>(d / divisor[k] / o.distance_unit_m);
      float& p = pooled(kept[k].x / pool, kept[k].y / pool);
      p = std::min(p, v);
    }
    const Cell rc = ob.robot_nodes[r].cell;
    for (std::size_t f = 0; f < frontiers; ++f) {
      const Cell c = ob.frontier_nodes[f].cell;
      const float d = pooled[c];
      ob.distances[r * frontiers + f] = d;
      ob.unreachable[r * frontiers + f] = d > o.reachable_within;
      ob.outside_window[r * frontiers + f] =
          std::abs(c.x - rc.x) > half_window_cells || std::abs(c.y - rc.y) > half_window_cells;
    }
    ob.distance_fields.push_back(std::move(pooled));
  }
  return ob;
}

}  // namespace comap::planning
