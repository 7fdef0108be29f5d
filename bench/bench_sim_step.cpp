// One simulator step (physics for every robot, then every robot's 96x96
// depth) for fleets of 1, 3, 8 and 32 robots.
//   bench_sim_step [scene-preset:seed] [steps]
#include <cstdio>
#include <map>
#include <string>

#include "bench_util.hpp"
#include "comap/core/rng.hpp"
#include "comap/sim/fleet_sim.hpp"
#include "comap/sim/scene_generator.hpp"

using namespace comap;
using namespace comap::sim;

int main(int argc, char** argv) {
  const std::string spec = argc > 1 ? argv[1] : "mp3d-middle:1";
  const int steps = argc > 2 ? std::stoi(argv[2]) : 200;
  const Scene scene = bench::scene_of(spec);
  std::printf("scene %s (%.0f m²), %d steps per fleet, renderer embree, all cores\n\n", scene.name.c_str(),
              scene.explorable_area_m2, steps);
  std::printf("| robots | physics ms/step | depth ms/step | total ms/step | per robot ms |\n|---|---|---|---|---|\n");
  for (int n : {1, 3, 8, 32}) {
    Config config;
    FleetSim sim(scene, config);
    for (int i = 0; i < n; ++i) sim.add_robot().value();
    Rng rng(7);
    std::vector<double> physics, depth;
    for (int t = 0; t < steps; ++t) {
      std::map<RobotId, Action> actions;
      for (const auto& id : sim.robot_ids()) actions[id] = static_cast<Action>(rng.uniform_int(1, 3));
      physics.push_back(bench::median_seconds(1, [&] { sim.step(actions); }));
      depth.push_back(bench::median_seconds(1, [&] { sim.observe(); }));
    }
    std::sort(physics.begin(), physics.end());
    std::sort(depth.begin(), depth.end());
    const double p = physics[physics.size() / 2] * 1e3, d = depth[depth.size() / 2] * 1e3;
    std::printf("| %d | %.3f | %.3f | %.3f | %.3f |\n", n, p, d, p + d, (p + d) / n);
  }
  std::printf("\n(medians over the steps; total = physics + depth)\n");
}
