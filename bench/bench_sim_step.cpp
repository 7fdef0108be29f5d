// One simulator step (physics for every robot, then every robot's 96x96
// depth) for fleets of 1, 3, 8 and 32 robots. Depth both ways: rays to the
// camera's 10 m (sim.depth_reach camera, the anchor) and only as far as the
// mapper reads them (mapping, the default), on two simulators stepped in
// lockstep with the same actions, so that both render the same views.
//   bench_sim_step [scene-preset:seed] [steps]
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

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
  std::printf(
      "| robots | physics ms/step | depth ms/step, to the camera's range (anchor) | depth ms/step, as far as the "
      "mapper reads | depth speedup | total ms/step | per robot ms |\n|---|---|---|---|---|---|---|\n");
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2] * 1e3;
  };
  for (int n : {1, 3, 8, 32}) {
    Config camera_reach, mapping_reach;
    camera_reach.sim.depth_reach = "camera";
    mapping_reach.sim.depth_reach = "mapping";
    FleetSim anchor(scene, camera_reach), sim(scene, mapping_reach);
    for (int i = 0; i < n; ++i) anchor.add_robot().value(), sim.add_robot().value();
    Rng rng(7);
    std::vector<double> physics, depth_anchor, depth;
    for (int t = 0; t < steps; ++t) {
      std::map<RobotId, Action> actions;
      for (const auto& id : sim.robot_ids()) actions[id] = static_cast<Action>(rng.uniform_int(1, 3));
      physics.push_back(bench::median_seconds(1, [&] { sim.step(actions); }));
      anchor.step(actions);
      depth_anchor.push_back(bench::median_seconds(1, [&] { anchor.observe(); }));
      depth.push_back(bench::median_seconds(1, [&] { sim.observe(); }));
    }
    const double p = median(physics), da = median(depth_anchor), d = median(depth);
    std::printf("| %d | %.3f | %.3f | %.3f | %.2fx | %.3f | %.3f |\n", n, p, da, d, da / d, p + d, (p + d) / n);
  }
  std::printf("\n(medians over the steps; total = physics + depth as far as the mapper reads)\n");
}
