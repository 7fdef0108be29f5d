#pragma once
// The planning half of an exploration episode: for a fleet on a fused map,
// a global plan every global_period_steps steps (and early when a robot
// arrives at its goal), every step each robot's local planner and
// controller, goals a robot no longer gets closer to given up, and the
// termination test (no frontier reachable by any robot).
//
// The in-process episode and the planning service (comap-planner) both run
// this class, step for step on the same inputs, which is what makes a
// seeded run over DDS repeat the in-process one.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comap/core/action.hpp"
#include "comap/core/config.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/occupancy_map.hpp"
#include "comap/core/pose2.hpp"
#include "comap/core/result.hpp"
#include "comap/planning/global_planner.hpp"
#include "comap/planning/local_planner.hpp"

namespace comap::planning {

struct FleetPlannerOptions {
  Config config;
  std::string global_planner{"coscan"};
  std::string local_planner{"fmm"};
  /// Plan again before the cycle ends when a robot arrives at its goal
  /// (comap's choice: the paper replans every 25 steps only, which leaves
  /// such a robot idle until then).
  bool replan_when_idle{true};
  /// A robot that gets no closer to its goal than it has been for this many
  /// steps gives it up: the goal's frontier is left out of every later plan
  /// and of the termination test (comap's choice: some frontier cells border
  /// unknown pockets no camera can see, under low furniture or behind it, and
  /// the paper's criterion alone would then run every episode to the horizon).
  int give_up_after_steps{40};
};

/// A robot as the planner sees it at one step.
struct RobotStatus {
  RobotId id;
  Pose2 pose;
  bool bumped{false};
};

/// What the fleet planner decided at one step.
struct FleetDecision {
  bool done{false};          ///< no frontier is reachable: the episode is over, no actions
  std::string reason;        ///< "no_reachable_frontier" when done
  bool planned{false};       ///< a global plan ran at this step
  std::vector<Action> actions;  ///< one per robot, in the order of the robots passed in
};

/// Where the planner's time went, and how often it planned.
struct FleetPlannerStats {
  int plans{0};
  double global_planning_s{0};  ///< preparing the inputs plus the planner, summed over plans
  double plan_s{0};             ///< the same, counting only plans that assigned goals
  double local_planning_s{0};
  int goals_given_up{0};
};

class FleetPlanner final {
 public:
  /// Throws comap::Exception for an unknown global or local planner name.
  explicit FleetPlanner(const FleetPlannerOptions& options);
  ~FleetPlanner();
  FleetPlanner(const FleetPlanner&) = delete;
  FleetPlanner& operator=(const FleetPlanner&) = delete;

  /// One step: first the goals of the robots that stopped getting closer are
  /// given up (from the second call on), then a global plan when one is due,
  /// then each robot's action. `robots` lists every robot in the fleet now:
  /// one that is new joins (and a plan is due), one missing has left (its
  /// goal is free at the next plan). Ids must be distinct.
  Result<FleetDecision> decide(const OccupancyMap& map, const std::vector<RobotStatus>& robots);

  /// The goal a robot follows now, if any.
  std::optional<Point2> goal_of(const RobotId& id) const;
  /// Every goal this robot was given, in order.
  std::vector<Point2> goals_given(const RobotId& id) const;
  int cycle() const { return cycle_; }
  const FleetPlannerStats& stats() const { return stats_; }

 private:
  struct Robot;
  Robot* find(const RobotId& id);
  const Robot* find(const RobotId& id) const;
  void sync_fleet(const std::vector<RobotStatus>& robots);
  void give_up_stalled_goals(const std::vector<RobotStatus>& robots);
  /// False when no frontier is reachable.
  bool global_plan(const OccupancyMap& map, const std::vector<RobotStatus>& robots);

  FleetPlannerOptions options_;
  std::unique_ptr<GlobalPlanner> planner_;
  std::vector<std::unique_ptr<Robot>> robots_;  // in the order of the last decide() call
  std::vector<std::unique_ptr<Robot>> departed_;
  std::vector<Point2> past_goals_;
  std::vector<Point2> given_up_;
  int step_{0};  // decide() calls so far
  int cycle_{0};
  int last_plan_step_{-1};
  bool plan_due_{true};
  FleetPlannerStats stats_;
};

}  // namespace comap::planning
