// Time per global plan for every classic planner with 3 and 16 robots on a
// half-explored 480 x 480 map, and the time to prepare the planning input
// (frontiers plus one geodesic field per robot, shared by every planner).
// Anchor: the paper's 400 ms per plan for CoScan, 40 ms for NeuralCoMapping.
//   bench_planning [scene-preset:seed]
#include <cstdio>
#include <string>

#include "../tests/unit/planning/planning_fixture.hpp"
#include "bench_util.hpp"
#include "comap/mapping/frontiers.hpp"
#include "comap/planning/global_planner.hpp"

using namespace comap;

int main(int argc, char** argv) {
  const std::string spec = argc > 1 ? argv[1] : "mp3d-large:3";
  const auto colon = spec.find(':');
  const std::string preset = spec.substr(0, colon);
  const std::uint64_t seed = colon == std::string::npos ? 0 : std::stoull(spec.substr(colon + 1));
  std::printf("| robots | explored | frontier nodes | prepare ms (frontiers + fields) |");
  for (const auto& n : planning::global_planner_names()) std::printf(" %s ms |", n.c_str());
  std::printf("\n|---|---|---|---|");
  for (std::size_t i = 0; i < planning::global_planner_names().size(); ++i) std::printf("---|");
  std::printf("\n");
  for (int robots : {3, 16}) {
    // Explored in a disc around the first robot that covers about half the scene.
    const Scene scene = sim::generate_scene(preset, seed);
    double radius = 1.0;
    auto fixture = planning::testing::make_fixture(preset, seed, robots, radius);
    for (; radius < 40; radius += 0.5) {
      fixture.map = planning::testing::explored_disc(scene, fixture.robots[0].pose.translation(), radius);
      if (mapping::coverage(fixture.map, scene).percent >= 50) break;
    }
    fixture = planning::testing::make_fixture(preset, seed, robots, radius);
    const double explored = mapping::coverage(fixture.map, scene).percent;
    planning::PlanningInput in;
    const double t_prep =
        bench::median_seconds(5, [&] { in = planning::prepare_planning_input(fixture.map, fixture.robots); });
    std::printf("| %d | %.0f %% | %zu | %.2f |", robots, explored, in.frontiers.nodes.size(), t_prep * 1e3);
    for (const auto& name : planning::global_planner_names()) {
      auto planner = planning::make_global_planner(name);
      planner->plan(in);
      const double t = bench::median_seconds(21, [&] { planner->plan(in); });
      std::printf(" %.3f |", t * 1e3);
    }
    std::printf("\n");
  }
  std::printf("\nscene %s; plan times exclude the shared preparation; medians.\n", spec.c_str());
}
