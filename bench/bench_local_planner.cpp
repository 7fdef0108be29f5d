// The fmm local planner over a recorded exploration (3 robots, a real
// mapper, the fleet planner's goals): every step's request replayed to a
// planner that keeps and reuses goal fields (and stops each march at the
// cells it reads) against the anchor, one that marches every field in full
// as comap did before. Both answer every request identically (the
// FmmFieldReuse test checks it); this measures what the first saves.
//   bench_local_planner [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <map>

#include "comap/mapping/mapper.hpp"
#include "comap/planning/fleet_planner.hpp"
#include "comap/planning/local_planner.hpp"
#include "comap/sim/fleet_sim.hpp"
#include "comap/sim/scene_generator.hpp"

using namespace comap;

namespace {

struct Request {
  int map;  // index into Recording::maps
  std::size_t robot;
  Pose2 pose;
  Point2 goal;
};
struct Recording {
  std::vector<OccupancyMap> maps;  // the fused map at each step
  std::vector<Request> requests;
  int steps{0};
};

/// 250 steps of greedy exploration of gibson-middle:1 with 3 robots.
const Recording& recording() {
  static const Recording rec = [] {
    Recording r;
    Config config;
    config.seed = 1;
    const Scene scene = sim::generate_scene("gibson-middle", 1);
    sim::FleetSim fleet(scene, config);
    mapping::Mapper mapper(scene.map_geometry(config.map.size_cells), config.mapping, config.robot);
    planning::FleetPlannerOptions fo;
    fo.config = config;
    fo.global_planner = "greedy";
    planning::FleetPlanner planner(fo);
    std::vector<RobotId> ids;
    for (int i = 0; i < 3; ++i) {
      ids.push_back(fleet.add_robot().value());
      (void)mapper.add_robot(ids.back(), fleet.robot(ids.back())->pose);
    }
    auto observe = [&] {
      std::vector<mapping::DepthFrame> frames;
      const auto& c = fleet.camera();
      for (auto& o : fleet.observe())
        frames.push_back({o.id, o.step, o.pose, o.camera.height_m, {c.width, c.height, c.fx, c.fy, c.cx, c.cy}, std::move(o.depth)});
      mapper.integrate_all(frames);
    };
    observe();
    for (int step = 0; step < 250; ++step) {
      std::vector<planning::RobotStatus> status;
      for (const auto& id : ids) status.push_back({id, fleet.robot(id)->pose, fleet.robot(id)->bumped});
      const auto decision = planner.decide(mapper.map(), status).value();
      if (decision.done) break;
      r.maps.push_back(mapper.map());
      for (std::size_t i = 0; i < ids.size(); ++i)
        if (const auto goal = planner.goal_of(ids[i]))
          r.requests.push_back({static_cast<int>(r.maps.size()) - 1, i, status[i].pose, *goal});
      std::map<RobotId, Action> actions;
      for (std::size_t i = 0; i < ids.size(); ++i) actions[ids[i]] = decision.actions[i];
      fleet.step(actions);
      observe();
      ++r.steps;
    }
    return r;
  }();
  return rec;
}

void Replay(benchmark::State& state, bool reuse) {
  const Recording& rec = recording();
  planning::LocalPlannerOptions o = planning::LocalPlannerOptions::from(Config{});
  o.reuse_fields = reuse;
  long fields = 0, reused = 0;
  for (auto _ : state) {
    std::vector<std::unique_ptr<planning::LocalPlanner>> planners;
    for (int i = 0; i < 3; ++i) planners.push_back(planning::make_local_planner("fmm", o));
    for (const Request& q : rec.requests)
      benchmark::DoNotOptimize(planners[q.robot]->plan({&rec.maps[q.map], q.pose, q.goal, {}}));
    fields = reused = 0;
    for (const auto& p : planners) fields += p->stats().fields, reused += p->stats().fields_reused;
  }
  state.counters["steps"] = rec.steps;
  state.counters["requests"] = static_cast<double>(rec.requests.size());
  state.counters["fields"] = static_cast<double>(fields);
  state.counters["reused_pct"] = fields ? 100.0 * reused / fields : 0.0;
  // CPU time per environment step (all three robots' local plans).
  state.counters["ms_per_step"] =
      benchmark::Counter(rec.steps * 1e-3, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void Anchor_MarchEveryFieldInFull(benchmark::State& state) { Replay(state, false); }
void KeepAndReuseFields(benchmark::State& state) { Replay(state, true); }
BENCHMARK(Anchor_MarchEveryFieldInFull)->Unit(benchmark::kMillisecond);
BENCHMARK(KeepAndReuseFields)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
