#include "comap/planning/global_planner.hpp"

#include <algorithm>
#include <cmath>

#include "comap/core/result.hpp"
#include "comap/planning/fmm.hpp"

namespace comap::planning {

float PlanningInput::distance(std::size_t r, std::size_t n) const {
  return robot_fields[r][frontiers.nodes[n].cell];
}

bool PlanningInput::any_frontier_reachable() const {
  for (std::size_t r = 0; r < robots.size(); ++r)
    for (std::size_t n = 0; n < frontiers.nodes.size(); ++n)
      if (std::isfinite(distance(r, n))) return true;
  return false;
}

PlanningInput prepare_planning_input(const OccupancyMap& fused, std::vector<RobotInput> robots,
                                     const PrepareOptions& options) {
  PlanningInput in;
  in.map = fused;
  in.static_map = fused;
  const auto& g = fused.geometry();
  const double r = options.robot_radius_m;
  // The cells under the robots are floor they stand on (the mapper marks them free once they leave).
  for (const auto& robot : robots)
    for_each_cell_in_disc(g, robot.pose.translation(), r + g.resolution,
                          [&](Cell c) { in.static_map.set(c, CellState::kFree); });
  in.frontiers = mapping::extract_frontiers(in.static_map, options.mapping);
  if (!options.excluded.empty()) {
    auto& nodes = in.frontiers.nodes;
    nodes.erase(std::remove_if(nodes.begin(), nodes.end(),
                               [&](const mapping::FrontierNode& n) {
                                 for (const Point2& e : options.excluded)
                                   if ((n.position - e).norm() <= options.excluded_radius_m) return true;
                                 return false;
                               }),
                nodes.end());
  }

  in.passable = passable_cells(in.static_map, {r, true});
  // Unknown space counts as passable, but only near what is known: a path to
  // a frontier has no reason to wander far into the unknown, and the fields
  // stay small while the map is.
  constexpr double kUnknownMargin = 2.0;
  int x0 = g.width, x1 = -1, y0 = g.height, y1 = -1;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      if (in.static_map.explored()(x, y)) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  const int m = static_cast<int>(std::ceil(kUnknownMargin / g.resolution));
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      if (x < x0 - m || x > x1 + m || y < y0 - m || y > y1 + m) in.passable(x, y) = 0;
  // The other robots are no obstacles here: they move on, and a robot
  // standing in a corridor would otherwise cut the fleet off from everything
  // behind it (and end the episode early). The local planner keeps bodies apart.
  FastMarching fm;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Cell start = g.world_to_cell(robots[i].pose.translation());
    in.robot_fields.push_back(fm.solve(in.passable, g.contains(start) ? std::vector<Cell>{start} : std::vector<Cell>{}));
  }
  in.robots = std::move(robots);
  in.robot_radius_m = r;
  in.past_positions.resize(in.robots.size());
  return in;
}

// The classic planners live in classic_planners.cpp.
std::unique_ptr<GlobalPlanner> make_nearest_planner();
std::unique_ptr<GlobalPlanner> make_greedy_planner();
std::unique_ptr<GlobalPlanner> make_vorseg_planner();
std::unique_ptr<GlobalPlanner> make_mtsp_planner();
std::unique_ptr<GlobalPlanner> make_coscan_planner(std::uint64_t seed);

std::vector<std::string> global_planner_names() { return {"nearest", "greedy", "vorseg", "mtsp", "coscan"}; }

std::unique_ptr<GlobalPlanner> make_global_planner(const std::string& name, std::uint64_t seed) {
  if (name == "nearest") return make_nearest_planner();
  if (name == "greedy") return make_greedy_planner();
  if (name == "vorseg") return make_vorseg_planner();
  if (name == "mtsp") return make_mtsp_planner();
  if (name == "coscan") return make_coscan_planner(seed);
  std::string valid;
  for (const auto& n : global_planner_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw Exception(ErrorCode::kNotFound, "unknown global planner '" + name + "' (valid: " + valid + ")");
}

}  // namespace comap::planning
