#pragma once
// One exploration episode in process: a scene, a fleet, the mapper, a global
// planner every global_period_steps steps, and every step the local planner
// and controller for each robot (paper 4, 5.1). It ends when no frontier is
// reachable by any robot (geodesic, unknown passable) or at the horizon (5000
// steps; 10000 for scenes over 300 m²).
//
// The same code is the training environment and, cut at the DDS topics, the
// service deployment; the same seed gives the same episode.
//
// As a learning environment: step_until_decision() runs the robots until a
// global plan is due and hands out the planner's input with the reward of
// the period that ended; apply() takes the assignment back; reset() starts
// the next episode on the same scene without building the simulator again.
// run() and step() do the same with the planner the options name or hold.
//
// With a decentralised planner (GlobalPlanner::decentralised, ANS-DeCen)
// every robot also builds a map of its own from its own frames and plans and
// moves on it alone: a decision then hands out one input per robot whose
// plan is due. The fused map still measures coverage and the reward. A robot
// whose own map has no reachable frontier stops (it is asked again at each
// step); the episode ends when no robot has one (or at the horizon).

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"
#include "comap/episode/behaviour.hpp"
#include "comap/mapping/mapper.hpp"
#include "comap/planning/fleet_planner.hpp"
#include "comap/referee/coverage.hpp"
#include "comap/referee/rules.hpp"
#include "comap/sim/fleet_sim.hpp"

namespace comap::episode {

struct EpisodeOptions {
  Config config;                      ///< seed, robots, horizon, reward, ... (config.episode.robots are spawned at start)
  std::string global_planner{"coscan"};
  /// A planner instance to use instead of building `global_planner` by name,
  /// e.g. one policy shared by many environments.
  std::shared_ptr<const planning::GlobalPlanner> planner{};
  std::string local_planner{"fmm"};
  int max_steps{0};                   ///< 0: the paper's horizon for the scene's size
};

/// What a caller that plans for the fleet gets at each decision.
struct Decision {
  /// The global planner's input while the episode goes on; none once it is
  /// over. The critic's privileged extra, the ground-truth explorable map, is
  /// Episode::scene().explorable.
  std::optional<planning::PlanningInput> input;
  /// The period since the decision before (since the reset for the first one):
  int steps{0};
  double explored_m2_gained{0};
  double reward{0};                   ///< under config.episode's reward; 0 at the first decision
  bool terminated{false};             ///< no frontier is reachable: exploration is complete
  bool truncated{false};              ///< the horizon ended it
  /// Decentralised, instead of `input`: the input of each robot whose plan
  /// is due, on its own map with itself alone in it; apply() takes a goal
  /// for each, in this order.
  std::vector<planning::PlanningInput> robot_inputs;
  bool done() const { return terminated || truncated; }
  /// A plan is due: apply() waits for it.
  bool waiting() const { return input || !robot_inputs.empty(); }
  /// What the plan is for: the fleet's input, or every robot's.
  std::vector<const planning::PlanningInput*> inputs() const;
};

/// A decision's plans, one per input (Decision::inputs(), in order), as the
/// one assignment apply() takes: their goals one after another.
planning::Assignment joined(const std::vector<planning::Assignment>& plans);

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
  double reward{0};                   ///< summed over the decisions (config.episode's reward)
  int decisions{0};                   ///< periods rewarded: the global plans, and the end
  double global_plan_ms_mean{0};      ///< preparing the input plus the planner, per cycle
  int global_plans{0};
  int bumps{0};
  int goals_given_up{0};
  std::vector<double> coverage_curve; ///< coverage % after each step (index 0: before the first)
  std::vector<RobotRecord> robot_records;
  /// How the fleet moved; counted by the in-process episode (none from a
  /// run recorded over DDS).
  std::optional<Behaviour> behaviour;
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

  /// The next episode on the same scene with this seed: the same episode as
  /// a fresh Episode with that seed, without building the scene's physics
  /// and renderer again.
  void reset(std::uint64_t seed);
  /// The next episode on another scene.
  void reset(Scene scene, std::uint64_t seed);

  /// Robots join and leave between steps; the planners take them in at the next cycle.
  Result<RobotId> add_robot(const sim::SpawnRequest& request = {});
  Result<void> remove_robot(const RobotId& id);

  bool done() const { return done_; }
  int step_count() const { return step_; }
  int max_steps() const { return max_steps_; }
  /// One environment step, with a plan by the episode's planner when one is due.
  void step();
  /// Steps until done; `progress(step, coverage %)` is called every 25 steps.
  EpisodeResult run(const std::function<void(int, double)>& progress = nullptr);

  /// Steps until a global plan is due or the episode ends. With an input,
  /// hand the plan to apply(); called again before that, it returns the same
  /// decision. Once the episode is over: a decision without an input, with
  /// the last period's reward the first time and none after. The reference
  /// holds until the next call on this episode.
  const Decision& step_until_decision();
  /// The goals for the decision step_until_decision() handed out, one per
  /// robot in the order of its input.
  Result<void> apply(const planning::Assignment& assignment);

  EpisodeResult result() const;
  const OccupancyMap& map() const { return mapper_->map(); }
  /// With a decentralised planner, the map this robot built alone; null
  /// otherwise, or for a robot not in the episode.
  const OccupancyMap* own_map(const RobotId& id) const;
  /// 1 on the map's grid where a robot's centre has been this episode (the
  /// learned planner's trajectory channel).
  const GridMap<std::uint8_t>& trajectory() const { return trajectory_; }
  const Scene& scene() const { return sim_->scene(); }
  const sim::FleetSim& sim() const { return *sim_; }
  const Config& config() const { return options_.config; }
  std::optional<Point2> goal_of(const RobotId& id) const;
  double coverage_pct() const;
  TimeSplit time_split() const;

 private:
  enum class Phase { kIdle, kPlanDue, kPlanned };

  void start();
  void observe_and_map();
  /// Gives up stalled goals, takes in the fleet, asks for a plan when one is due.
  void begin_step();
  /// The robots act, the simulator steps, the mapper integrates.
  void finish_step();
  /// The reward of the period that ends now; starts the next period.
  void close_period();
  void end(const referee::Outcome& outcome);
  /// begin_step() for a decentralised planner: each robot on its own map.
  void begin_own_steps();
  Result<void> apply_own_plans(const planning::Assignment& assignment);
  /// The planner that gives this robot its goals (null for none).
  const planning::FleetPlanner* planner_of(const RobotId& id) const;
  planning::FleetPlannerStats planner_stats() const;

  /// What a robot knows alone, with a decentralised planner.
  struct OwnMap {
    mapping::Mapper mapper;                         ///< from its own frames only
    std::unique_ptr<planning::FleetPlanner> planner;  ///< a fleet of one on that map
    bool finished{false};                           ///< no frontier reachable on it now: the robot stops
  };

  EpisodeOptions options_;
  std::shared_ptr<const planning::GlobalPlanner> policy_;  ///< what step() and run() plan with
  std::unique_ptr<sim::FleetSim> sim_;
  std::optional<mapping::Mapper> mapper_;
  std::optional<referee::CoverageMeter> coverage_;  ///< of mapper_'s map, step by step
  std::optional<BehaviourMeter> behaviour_;
  const bool decentralised_;
  std::unique_ptr<planning::FleetPlanner> planner_;  ///< the fleet's; null when decentralised
  std::map<RobotId, OwnMap> own_;                    ///< decentralised: each robot's
  std::vector<std::pair<RobotId, std::unique_ptr<planning::FleetPlanner>>> departed_planners_;  ///< decentralised: of robots that left
  std::vector<RobotId> due_;                         ///< decentralised: whose inputs the pending decision holds
  std::vector<planning::RobotStatus> fleet_;  ///< the fleet as the step in progress began
  std::vector<RobotRecord> robots_;    ///< in the fleet now, in the simulator's order
  std::vector<RobotRecord> departed_;
  std::vector<double> coverage_curve_;
  GridMap<std::uint8_t> trajectory_;
  double explored_m2_{0};
  int step_{0};
  int max_steps_{0};
  bool done_{false};
  std::string terminated_by_;
  Phase phase_{Phase::kIdle};
  Decision decision_;                  ///< the last one handed out
  bool decision_pending_{false};       ///< handed out, not yet applied
  bool closed_{false};                 ///< the end's decision was handed out
  int period_start_step_{0};
  double period_start_m2_{0};
  double reward_{0};
  int decisions_{0};
  TimeSplit time_;
};

}  // namespace comap::episode
