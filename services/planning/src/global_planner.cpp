#include "comap/planning/global_planner.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>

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

namespace {

/// The bounding box of the explored cells, [x0, x1] x [y0, y1]; x1 < 0 when none.
struct Box {
  int x0, x1, y0, y1;
};
Box explored_box(const OccupancyMap& map) {
  const auto& g = map.geometry();
  Box b{g.width, -1, g.height, -1};
  const std::uint8_t* e = map.explored().data().data();
  for (int y = 0; y < g.height; ++y) {
    const std::uint8_t* row = e + static_cast<std::size_t>(y) * g.width;
    std::uint8_t any = 0;  // an OR over the row (vectorised) skips unknown rows fast
    for (int x = 0; x < g.width; ++x) any |= row[x];
    if (!any) continue;
    int first = 0, last = g.width - 1;
    while (!row[first]) ++first;
    while (!row[last]) --last;
    b.x0 = std::min(b.x0, first), b.x1 = std::max(b.x1, last), b.y0 = std::min(b.y0, y), b.y1 = std::max(b.y1, y);
  }
  return b;
}

}  // namespace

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
  const Box b = explored_box(in.static_map);
  const int m = static_cast<int>(std::ceil(kUnknownMargin / g.resolution));
  for (int y = 0; y < g.height; ++y) {
    std::uint8_t* row = in.passable.data().data() + static_cast<std::size_t>(y) * g.width;
    if (y < b.y0 - m || y > b.y1 + m) {
      std::fill_n(row, g.width, 0);
      continue;
    }
    std::fill(row, row + std::clamp(b.x0 - m, 0, g.width), 0);
    std::fill(row + std::clamp(b.x1 + m + 1, 0, g.width), row + g.width, 0);
  }
  // The other robots are no obstacles here: they move on, and a robot
  // standing in a corridor would otherwise cut the fleet off from everything
  // behind it (and end the episode early). The local planner keeps bodies apart.
  // A field marched only to the horizon holds the whole field's values up to
  // it bit for bit (the march freezes cells in the same order and stops).
  FastMarching fm;
  const float horizon = options.field_horizon_m;
  const auto& nodes = in.frontiers.nodes;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Point2 at = robots[i].pose.translation();
    const Cell start = g.world_to_cell(at);
    const std::vector<Cell> sources = g.contains(start) ? std::vector<Cell>{start} : std::vector<Cell>{};
    GridMap<float>& field = in.robot_fields.emplace_back();
    // No path is shorter than the straight line: with no node that close
    // (a margin for the march's rounding), no node is within the horizon.
    const double straight = horizon * 1.001 + 2 * g.resolution;
    const bool near = std::isfinite(horizon) && std::any_of(nodes.begin(), nodes.end(), [&](const mapping::FrontierNode& n) {
                        return (n.position - at).norm() <= straight;
                      });
    if (near) {
      fm.solve(in.passable, sources, field, horizon);
      if (std::any_of(nodes.begin(), nodes.end(), [&](const mapping::FrontierNode& n) { return std::isfinite(field[n.cell]); }))
        continue;
    }
    fm.solve(in.passable, sources, field);
  }
  in.robots = std::move(robots);
  in.robot_radius_m = r;
  in.past_positions.resize(in.robots.size());
  return in;
}

std::vector<Assignment> GlobalPlanner::plan_all(const std::vector<const PlanningInput*>& inputs) const {
  std::vector<Assignment> out;
  out.reserve(inputs.size());
  for (const PlanningInput* in : inputs) out.push_back(plan(*in));
  return out;
}

// The classic planners live in classic_planners.cpp.
std::unique_ptr<GlobalPlanner> make_nearest_planner();
std::unique_ptr<GlobalPlanner> make_greedy_planner();
std::unique_ptr<GlobalPlanner> make_vorseg_planner();
std::unique_ptr<GlobalPlanner> make_mtsp_planner();
std::unique_ptr<GlobalPlanner> make_coscan_planner();

namespace {

struct Entry {
  std::string name;
  PlannerTraits traits;
  GlobalPlannerFactory factory;
};

/// The registry, built on first use (so registering from another library's
/// static initialiser cannot run before it exists). Guarded: environments on
/// several threads may look planners up while a plugin registers one.
struct Registry {
  std::mutex mutex;
  std::vector<Entry> entries;

  Registry() {
    const auto classic = [](std::unique_ptr<GlobalPlanner> (*make)()) {
      return [make](const Config&) { return make(); };
    };
    entries.push_back({"nearest", {false, false, false}, classic(make_nearest_planner)});
    entries.push_back({"greedy", {}, classic(make_greedy_planner)});
    entries.push_back({"vorseg", {}, classic(make_vorseg_planner)});
    entries.push_back({"mtsp", {}, classic(make_mtsp_planner)});
    entries.push_back({"coscan", {true, false, true}, classic(make_coscan_planner)});
  }

  const Entry& find(const std::string& name) {
    for (const Entry& e : entries)
      if (e.name == name) return e;
    std::string valid;
    for (const Entry& e : entries) valid += (valid.empty() ? "" : ", ") + e.name;
    throw Exception(ErrorCode::kNotFound, "unknown global planner '" + name + "' (valid: " + valid + ")");
  }
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void register_global_planner(const std::string& name, PlannerTraits traits, GlobalPlannerFactory factory) {
  if (name.empty() || !factory) throw Exception(ErrorCode::kInvalidArgument, "a global planner needs a name and a factory");
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  for (const Entry& e : r.entries)
    if (e.name == name) throw Exception(ErrorCode::kAlreadyExists, "global planner '" + name + "' is registered already");
  r.entries.push_back({name, traits, std::move(factory)});
}

std::vector<std::string> global_planner_names() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const Entry& e : r.entries) names.push_back(e.name);
  return names;
}

PlannerTraits global_planner_traits(const std::string& name) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  return r.find(name).traits;
}

std::unique_ptr<GlobalPlanner> make_global_planner(const std::string& name, const Config& config) {
  Registry& r = registry();
  GlobalPlannerFactory factory;
  {
    std::lock_guard lock(r.mutex);
    factory = r.find(name).factory;
  }
  return factory(config);  // outside the lock: loading a model may take a while
}

}  // namespace comap::planning
