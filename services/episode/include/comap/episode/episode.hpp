#pragma once
// One exploration episode in process: a scene, a fleet, the mapper, a global
// planner every global_period_steps steps, and every step the local planner
// and controller for each robot (paper 4, 5.1). It ends when no frontier is
// reachable by any robot (geodesic, unknown passable) or at the horizon (5000
// steps; 10000 for scenes over 300 m²).
//
// The same code is the training environment and, cut at the DDS topics, the
// service deployment; the same seed gives the same episode.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"
#include "comap/mapping/mapper.hpp"
#include "comap/planning/fleet_planner.hpp"
#include "comap/sim/fleet_sim.hpp"

namespace comap::episode {

struct EpisodeOptions {
  Config config;                      ///< seed, robots, horizon, ... (config.episode.robots are spawned at start)
  std::string global_planner{"coscan"};
  std::string local_planner{"fmm"};
  int max_steps{0};                   ///< 0: the paper's horizon for the scene's size
  bool replan_when_idle{true};        ///< see planning::FleetPlannerOptions
  int give_up_after_steps{40};        ///< see planning::FleetPlannerOptions

  planning::FleetPlannerOptions planner_options() const {
    return {config, global_planner, local_planner, replan_when_idle, give_up_after_steps};
  }
};

struct RobotRecord {
  RobotId id;
  int joined_step{0};
  int left_step{-1};                  ///< -1 while in the episode
  std::vector<Pose2> trajectory;      ///< one pose per step it was in
  std::vector<Point2> goals;          ///< every goal it was given
  int bumps{0};
};

struct EpisodeResult {
  std::string scene;
  double scene_area_m2{0};
  std::string planner;
  int robots{0};
  std::uint64_t seed{0};
  int steps{0};
  double coverage_pct{0};
  double explored_m2{0};
  std::string terminated_by;          ///< "no_reachable_frontier" or "horizon"
  double global_plan_ms_mean{0};      ///< preparing the input plus the planner, per cycle
  int global_plans{0};
  int bumps{0};
  int goals_given_up{0};
  std::vector<double> coverage_curve; ///< coverage % after each step (index 0: before the first)
  std::vector<RobotRecord> robot_records;
};

/// Where the time of an episode went, in seconds.
struct TimeSplit {
  double sim{0}, mapping{0}, local_planning{0}, global_planning{0}, bookkeeping{0};
};

class Episode final {
 public:
  /// Spawns config.episode.robots robots and takes the first observations.
  /// Throws comap::Exception for an unknown planner name or a failed spawn.
  Episode(Scene scene, const EpisodeOptions& options);
  ~Episode();
  Episode(const Episode&) = delete;
  Episode& operator=(const Episode&) = delete;

  /// Robots join and leave between steps; the planners take them in at the next cycle.
  Result<RobotId> add_robot(const sim::SpawnRequest& request = {});
  Result<void> remove_robot(const RobotId& id);

  bool done() const { return done_; }
  int step_count() const { return step_; }
  int max_steps() const { return max_steps_; }
  /// One environment step (a global plan first when one is due).
  void step();
  /// Steps until done; `progress(step, coverage %)` is called every 25 steps.
  EpisodeResult run(const std::function<void(int, double)>& progress = nullptr);

  EpisodeResult result() const;
  const OccupancyMap& map() const { return mapper_.map(); }
  const Scene& scene() const { return sim_.scene(); }
  const sim::FleetSim& sim() const { return sim_; }
  std::optional<Point2> goal_of(const RobotId& id) const;
  double coverage_pct() const;
  const TimeSplit& time_split() const { return time_; }

 private:
  void observe_and_map();

  EpisodeOptions options_;
  sim::FleetSim sim_;
  mapping::Mapper mapper_;
  planning::FleetPlanner planner_;
  std::vector<RobotRecord> robots_;    ///< in the fleet now, in the simulator's order
  std::vector<RobotRecord> departed_;
  std::vector<double> coverage_curve_;
  int step_{0};
  int max_steps_{0};
  bool done_{false};
  std::string terminated_by_;
  TimeSplit time_;
};

}  // namespace comap::episode
