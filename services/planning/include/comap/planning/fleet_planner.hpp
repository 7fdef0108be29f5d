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

#include <chrono>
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
  Config config;  ///< planning.replan_when_idle and planning.give_up_after_steps among it
  std::string global_planner{"coscan"};
  std::string local_planner{"fmm"};
  /// A planner instance to use instead of building `global_planner` by name:
  /// one policy shared by many environments (planners are const and thread-safe).
  std::shared_ptr<const GlobalPlanner> planner{};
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

/// What the first half of a step found (FleetPlanner::begin_step).
struct StepStart {
  bool done{false};                      ///< no frontier is reachable: the episode is over
  std::optional<PlanningInput> input;    ///< a global plan is due: what the planner needs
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

  /// One step with the planner it holds: begin_step(), the plan when one
  /// is due, assign(), act().
  Result<FleetDecision> decide(const OccupancyMap& map, const std::vector<RobotStatus>& robots);

  /// A step in three calls, for a caller that plans itself (one batched
  /// policy for many environments). First the goals of the robots that
  /// stopped getting closer are given up (from the second step on), then the
  /// fleet is taken as it is now: `robots` lists every robot in it, one that
  /// is new joins (and a plan is due), one missing has left (its goal is free
  /// at the next plan). Ids must be distinct. When a plan is due, the input
  /// comes back: hand its assignment to assign() before act().
  Result<StepStart> begin_step(const OccupancyMap& map, const std::vector<RobotStatus>& robots);
  /// The goals of the plan begin_step asked for, one per robot in its order.
  Result<void> assign(const Assignment& assignment);
  /// Each robot's action toward its goal, in the order begin_step was given.
  Result<std::vector<Action>> act(const OccupancyMap& map, const std::vector<RobotStatus>& robots);

  /// The goal a robot follows now, if any.
  std::optional<Point2> goal_of(const RobotId& id) const;
  /// Every goal this robot was given, in order.
  std::vector<Point2> goals_given(const RobotId& id) const;
  int cycle() const { return cycle_; }
  const GlobalPlanner& global_planner() const { return *planner_; }
  const FleetPlannerStats& stats() const { return stats_; }

 private:
  struct Robot;
  Robot* find(const RobotId& id);
  const Robot* find(const RobotId& id) const;
  void sync_fleet(const std::vector<RobotStatus>& robots);
  void give_up_stalled_goals(const std::vector<RobotStatus>& robots);
  bool plan_due() const;

  enum class Phase { kIdle, kPlanDue, kPlanned };

  FleetPlannerOptions options_;
  std::shared_ptr<const GlobalPlanner> planner_;
  std::vector<std::unique_ptr<Robot>> robots_;  // in the order of the last decide() call
  std::vector<std::unique_ptr<Robot>> departed_;
  std::vector<Point2> past_goals_;
  std::vector<Point2> given_up_;
  int step_{0};  // decide() calls so far
  int cycle_{0};
  int last_plan_step_{-1};
  bool plan_due_{true};
  Phase phase_{Phase::kIdle};
  std::vector<Point2> plan_positions_;  // the robots' positions when the pending plan was prepared
  std::chrono::steady_clock::time_point plan_started_;
  FleetPlannerStats stats_;
};

}  // namespace comap::planning
