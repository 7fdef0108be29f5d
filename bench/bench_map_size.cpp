// What a map larger than the paper's 480 x 480 cells costs. One office floor
// plan (tests/unit/sim/office_floor_plan.hpp) is loaded twice in one run:
// with --crop, on the paper's 480 x 480 map (the anchor), and whole, its map
// following its extent; larger offices follow, up to about the largest map.
// Every map holds the same explored part: three robots at the central
// corridor crossing and the scene's true occupancy within 15 m of them, so
// the rows differ in the map's size, not in what has been explored. Times
// are CPU time (see seconds_of), medians.
//   bench_map_size [WxH ...]     building sizes in metres (default 54x59 102x102 200x200)
#include <algorithm>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <unistd.h>

#include "../tests/unit/planning/planning_fixture.hpp"
#include "../tests/unit/sim/office_floor_plan.hpp"
#include "comap/core/map_codec.hpp"
#include "comap/dds/convert.hpp"
#include "comap/mapping/frontiers.hpp"
#include "comap/planning/fmm.hpp"
#include "comap/planning/global_planner.hpp"
#include "comap/sim/map_loader.hpp"

using namespace comap;
namespace fs = std::filesystem;

namespace {

/// One map and what is measured on it.
struct Case {
  std::string name;
  OccupancyMap map;
  std::vector<planning::RobotInput> robots;
  std::vector<double> fmm, frontiers, prepare;
  std::vector<std::vector<double>> plan;  ///< per planner, preparation included
  std::size_t frontier_nodes{0}, snapshot_bytes{0}, snapshot_full_bytes{0};
};

std::size_t snapshot_message_bytes(const OccupancyMap& map) {
  const msg::MapSnapshot m = dds::to_msg(encode_snapshot(map), 0);
  return msg::MapSnapshot::getCdrSerializedSize(m);
}

Case make_case(const std::string& name, const Scene& scene) {
  // The building's centre, where its middle corridors cross (the crop is
  // centred on the floor plan's free space, so it is the same point).
  const Point2 centre = scene.grid.origin + 0.5 * Point2{scene.grid.width_m(), scene.grid.height_m()};
  Case c{name, planning::testing::explored_disc(scene, centre, 15.0, 0), {}, {}, {}, {}, {}, 0, 0, 0};
  for (int i = 0; i < 3; ++i)
    c.robots.push_back({RobotId("robot_" + std::to_string(i)), Pose2(centre.x + 0.5 * (i - 1), centre.y, 0)});
  const auto& g = c.map.geometry();
  for (const auto& r : c.robots)  // their bodies, as the mapper puts them
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        if ((g.cell_center({x, y}) - r.pose.translation()).norm() <= 0.18) c.map.set({x, y}, CellState::kOccupied);
  c.plan.resize(planning::global_planner_names().size());
  c.snapshot_bytes = snapshot_message_bytes(c.map);
  c.snapshot_full_bytes = snapshot_message_bytes(planning::testing::explored_disc(scene, centre, 1e4, 0));
  return c;
}

/// The process's CPU time (every thread's, OpenCV's included): on this 2-core
/// machine shared at a load of 10 and more, wall time mostly measures how
/// often a call is descheduled, which grows with its length and would inflate
/// every ratio.
double seconds_of(const std::function<void()>& f) {
  auto now = [] {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  const double t0 = now();
  f();
  return now() - t0;
}

double median_ms(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return 1e3 * t[t.size() / 2];
}

/// Every measurement round visits every map in turn, so that the load of this
/// shared machine drifts over all of them alike.
void measure(std::vector<Case>& cases, int rounds) {
  const auto names = planning::global_planner_names();
  std::vector<planning::PlanningInput> inputs(cases.size());
  std::vector<std::vector<std::unique_ptr<planning::GlobalPlanner>>> planners(cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    inputs[i] = planning::prepare_planning_input(cases[i].map, cases[i].robots);
    cases[i].frontier_nodes = inputs[i].frontiers.nodes.size();
    for (const auto& n : names) planners[i].push_back(planning::make_global_planner(n));
  }
  planning::FastMarching fm;
  GridMap<float> field;
  for (int round = 0; round < rounds; ++round)
    for (std::size_t i = 0; i < cases.size(); ++i) {
      Case& c = cases[i];
      // One field over the cells the preparation lets a body go, from the first robot.
      const Cell source = c.map.geometry().world_to_cell(c.robots[0].pose.translation());
      c.fmm.push_back(seconds_of([&] { fm.solve(inputs[i].passable, {source}, field); }));
      c.frontiers.push_back(seconds_of([&] { (void)mapping::extract_frontiers(inputs[i].static_map); }));
      c.prepare.push_back(seconds_of([&] { inputs[i] = planning::prepare_planning_input(c.map, c.robots); }));
      for (std::size_t k = 0; k < names.size(); ++k)
        c.plan[k].push_back(seconds_of([&] {
          inputs[i] = planning::prepare_planning_input(c.map, c.robots);
          (void)planners[i][k]->plan(inputs[i]);
        }));
    }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::pair<double, double>> sizes;
  for (int i = 1; i < argc; ++i) {
    double w = 0, h = 0;
    if (std::sscanf(argv[i], "%lfx%lf", &w, &h) != 2 || !(w >= 10 && h >= 10)) {
      std::fprintf(stderr, "bench_map_size: '%s' is not WxH in metres (each >= 10), e.g. 54x59\n", argv[i]);
      return 2;
    }
    sizes.emplace_back(w, h);
  }
  if (sizes.empty()) sizes = {{54, 59}, {102, 102}, {200, 200}};
  const int rounds = 15;
  const fs::path dir = fs::temp_directory_path() / ("comap_bench_map_size_" + std::to_string(getpid()));

  std::vector<Case> cases;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const auto [w, h] = sizes[i];
    char name[64];
    std::snprintf(name, sizeof name, "office %gx%g m", w, h);
    sim::testing::OfficePlan plan;
    plan.width_m = w, plan.height_m = h;
    const std::string yaml = sim::testing::write_office_plan(dir, plan, "office" + std::to_string(i));
    if (i == 0) {
      sim::MapLoadOptions crop;
      crop.crop = true;
      cases.push_back(make_case(std::string(name) + ", --crop", sim::load_ros_map(yaml, {}, {}, crop)));
    }
    cases.push_back(make_case(name, sim::load_ros_map(yaml)));
  }
  fs::remove_all(dir);
  measure(cases, rounds);

  const auto names = planning::global_planner_names();
  std::printf("| map | cells | frontier nodes | FMM ms | frontiers ms | prepare ms |");
  for (const auto& n : names) std::printf(" %s ms |", n.c_str());
  std::printf(" snapshot B | snapshot B, all known |\n|---|---|---|---|---|---|");
  for (std::size_t i = 0; i < names.size(); ++i) std::printf("---|");
  std::printf("---|---|\n");
  for (const Case& c : cases) {
    std::printf("| %s | %d x %d | %zu | %.2f | %.2f | %.2f |", c.name.c_str(), c.map.geometry().width,
                c.map.geometry().height, c.frontier_nodes, median_ms(c.fmm), median_ms(c.frontiers),
                median_ms(c.prepare));
    for (const auto& t : c.plan) std::printf(" %.2f |", median_ms(t));
    std::printf(" %zu | %zu |\n", c.snapshot_bytes, c.snapshot_full_bytes);
  }
  std::printf("\nratios against the first row (the paper's 480 x 480 map):\n\n| map | cells | FMM | frontiers | prepare |");
  for (const auto& n : names) std::printf(" %s |", n.c_str());
  std::printf(" snapshot | snapshot, all known |\n|---|---|---|---|---|");
  for (std::size_t i = 0; i < names.size(); ++i) std::printf("---|");
  std::printf("---|---|\n");
  const Case& a = cases.front();
  auto cells = [](const Case& c) { return static_cast<double>(c.map.geometry().cell_count()); };
  for (const Case& c : cases) {
    std::printf("| %s | %.2f | %.2f | %.2f | %.2f |", c.name.c_str(), cells(c) / cells(a),
                median_ms(c.fmm) / median_ms(a.fmm), median_ms(c.frontiers) / median_ms(a.frontiers),
                median_ms(c.prepare) / median_ms(a.prepare));
    for (std::size_t k = 0; k < c.plan.size(); ++k) std::printf(" %.2f |", median_ms(c.plan[k]) / median_ms(a.plan[k]));
    std::printf(" %.2f | %.2f |\n", static_cast<double>(c.snapshot_bytes) / a.snapshot_bytes,
                static_cast<double>(c.snapshot_full_bytes) / a.snapshot_full_bytes);
  }
  std::printf("\nprocess CPU time, medians of %d rounds, each visiting every map in turn; plan times include the preparation "
              "(frontiers plus one field per robot); FMM: one field from the first robot; snapshot: the "
              "CDR-serialised map/snapshot message.\n", rounds);
}
