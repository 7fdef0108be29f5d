#pragma once
// A partly explored map of a real generated scene, and robots in it, for planning tests.

#include <cmath>
#include <map>

#include "comap/planning/global_planner.hpp"
#include "comap/referee/coverage.hpp"
#include "comap/sim/fleet_sim.hpp"
#include "comap/sim/scene_analysis.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::planning::testing {

/// The scene's true occupancy (obstacle band) inside a disc of `radius_m`
/// around `centre`, unknown elsewhere, in the scene's map of `size_cells`
/// (as map.size_cells: 0 fits the scene).
inline OccupancyMap explored_disc(const Scene& scene, Point2 centre, double radius_m, int size_cells = 480) {
  const RobotConfig robot;
  const MappingConfig mapping;
  const auto obstacles =
      sim::rasterize(scene.boxes, scene.grid, mapping.floor_offset_m, robot.height_m + mapping.head_offset_m);
  OccupancyMap m(scene.map_geometry(size_cells));
  const auto& g = m.geometry();
  for (int y = 0; y < scene.grid.height; ++y)
    for (int x = 0; x < scene.grid.width; ++x) {
      const Point2 c = scene.grid.cell_center({x, y});
      if ((c - centre).norm() > radius_m) continue;
      m.set(g.world_to_cell(c), obstacles(x, y) ? CellState::kOccupied : CellState::kFree);
    }
  return m;
}

struct Fixture {
  Scene scene;
  OccupancyMap map;
  std::vector<RobotInput> robots;
};

/// `robots` robots spawned the way episodes spawn them, in a map explored
/// `radius_m` around the first one, with their bodies in it as the mapper puts them.
inline Fixture make_fixture(const std::string& preset, std::uint64_t scene_seed, int robots, double radius_m,
                            std::uint64_t seed = 1) {
  Fixture f{sim::generate_scene(preset, scene_seed), {}, {}};
  Config config;
  config.seed = seed;
  sim::FleetSim fleet(f.scene, config);
  for (int i = 0; i < robots; ++i) {
    const auto id = fleet.add_robot().value();
    f.robots.push_back({id, fleet.robot(id)->pose});
  }
  f.map = explored_disc(f.scene, f.robots[0].pose.translation(), radius_m);
  const auto& g = f.map.geometry();
  for (const auto& r : f.robots)
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        if ((g.cell_center({x, y}) - r.pose.translation()).norm() <= config.robot.radius_m)
          f.map.set({x, y}, CellState::kOccupied);
  return f;
}

/// The benchmarks' map: mp3d-large:3 explored in a disc around the first
/// robot that covers about half the scene, with `robots` robots (cached).
inline const Fixture& half_explored(int robots) {
  static std::map<int, Fixture> cache;
  if (const auto it = cache.find(robots); it != cache.end()) return it->second;
  const Scene scene = sim::generate_scene("mp3d-large", 3);
  double radius = 1.0;
  auto f = make_fixture("mp3d-large", 3, robots, radius);
  for (; radius < 40; radius += 0.5) {
    f.map = explored_disc(scene, f.robots[0].pose.translation(), radius);
    if (referee::coverage(f.map, scene).percent >= 50) break;
  }
  return cache.emplace(robots, make_fixture("mp3d-large", 3, robots, radius)).first->second;
}

}  // namespace comap::planning::testing
