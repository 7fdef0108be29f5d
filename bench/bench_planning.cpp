// Time per global plan for every classic planner with 3 and 16 robots on a
// half-explored 480 x 480 map, counted as a planning cycle costs it: the
// shared preparation (frontiers plus one geodesic field per robot) and the
// plan together, with the preparation alone beside them. The paper's own
// figures (400 ms per plan for CoScan, 40 ms for NeuralCoMapping on a GPU)
// come from another machine and other inputs: they are quoted, never
// divided by.
//   bench_planning [scene-preset:seed]
#include <cstdio>
#include <string>

#include "../tests/unit/planning/planning_fixture.hpp"
#include "bench_util.hpp"
#include "comap/mapping/frontiers.hpp"
#include "comap/referee/coverage.hpp"
#include "comap/planning/global_planner.hpp"

using namespace comap;

namespace {
// Runs per planner, each timed in CPU time (bench::cpu_seconds).
constexpr int kRepeats = 11;
}  // namespace

int main(int argc, char** argv) {
  const std::string spec = argc > 1 ? argv[1] : "mp3d-large:3";
  const auto colon = spec.find(':');
  const std::string preset = spec.substr(0, colon);
  const std::uint64_t seed = colon == std::string::npos ? 0 : std::stoull(spec.substr(colon + 1));
  std::printf("| robots | explored | frontier nodes | preparation alone ms (frontiers + fields) |");
  for (const auto& n : planning::global_planner_names()) std::printf(" %s ms (with preparation) |", n.c_str());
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
      if (referee::coverage(fixture.map, scene).percent >= 50) break;
    }
    fixture = planning::testing::make_fixture(preset, seed, robots, radius);
    const double explored = referee::coverage(fixture.map, scene).percent;
    // Each run prepares the input and plans on it, timed apart, the planners
    // taking turns so that a slow spell of this shared machine hits them all
    // alike: a planner's figure is the median of its runs' sums, the
    // preparation's the median over every run.
    const planning::PlanningInput in = planning::prepare_planning_input(fixture.map, fixture.robots);
    std::vector<std::unique_ptr<planning::GlobalPlanner>> planners;
    for (const auto& name : planning::global_planner_names()) {
      planners.push_back(planning::make_global_planner(name));
      planners.back()->plan(in);
    }
    std::vector<double> prep;
    std::vector<std::vector<double>> sums(planners.size());
    for (int i = 0; i < kRepeats; ++i)
      for (std::size_t p = 0; p < planners.size(); ++p) {
        const double t0 = bench::cpu_seconds();
        const planning::PlanningInput fresh = planning::prepare_planning_input(fixture.map, fixture.robots);
        const double t1 = bench::cpu_seconds();
        planners[p]->plan(fresh);
        const double t2 = bench::cpu_seconds();
        prep.push_back(t1 - t0);
        sums[p].push_back(t2 - t0);
      }
    std::vector<double> with_prep;
    for (const auto& s : sums) with_prep.push_back(bench::median(s));
    std::printf("| %d | %.0f %% | %zu | %.2f |", robots, explored, in.frontiers.nodes.size(),
                bench::median(prep) * 1e3);
    for (const double t : with_prep) std::printf(" %.2f |", t * 1e3);
    std::printf("\n");
  }
  std::printf("\nscene %s; median CPU times of %d runs a planner; every plan time includes the shared preparation.\n",
              spec.c_str(), kRepeats);
  std::printf(
      "The paper quotes 400 ms per global plan for CoScan and 40 ms for NeuralCoMapping (on a GPU), measured "
      "on the authors' machine and inputs: a quote of another machine, not a ratio.\n");
}
