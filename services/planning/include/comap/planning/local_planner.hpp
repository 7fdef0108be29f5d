#pragma once
// Local planning: the next waypoint toward a robot's goal, replanned every
// step on the current map (paper 4.3), the action that moves the robot
// toward it (eq. 8), and recovery when a robot is stuck against something.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comap/core/action.hpp"
#include "comap/core/config.hpp"
#include "comap/core/occupancy_map.hpp"
#include "comap/core/result.hpp"

namespace comap::planning {

/// Eq. 8 (with the paper's typo fixed): forward when |angle to the waypoint|
/// < threshold, otherwise turn toward it.
Action control_action(const Pose2& robot, Point2 waypoint, double threshold_deg);

struct LocalPlanRequest {
  const OccupancyMap* map{nullptr};  ///< the fused map (robots in it)
  Pose2 robot;
  Point2 goal;
  std::vector<Point2> other_robots;  ///< bodies to keep clear of, besides the map's
};

struct LocalPlan {
  Point2 waypoint;
  bool reached{false};  ///< the robot is within the goal radius
};

struct LocalPlannerOptions {
  double robot_radius_m{0.18};
  double goal_radius_m{0.25};    ///< "reached" within this
  double lookahead_m{0.5};       ///< waypoints are chosen this far out (ANS: 5 cells)
  double crop_margin_m{3.0};     ///< plan in the box around robot and goal, this much larger
  bool obstacle_resistance{true};
  double epsilon{0.001}, tau{4.0}, lambda_o{0.25};
  double ompl_time_limit_s{0.02};
  /// "fmm": march a goal's field only until the cells a step reads are
  /// frozen, and answer a later step from it while the map has not changed
  /// where it was marched. The same waypoints bit for bit either way; false
  /// marches every step's field in full (to measure what this saves).
  bool reuse_fields{true};

  static LocalPlannerOptions from(const Config& c);
};

/// How often a planner built a goal's field, and how often an earlier one answered.
struct LocalPlannerStats {
  long fields{0};         ///< fields a step needed (up to two a plan: the crop, then the whole map)
  long fields_reused{0};  ///< of those, answered by the field of an earlier step
};

/// One interface, two planners: "fmm" (the paper's, with eq. 7) and "ompl"
/// (RRT-Connect over the inflated grid).
class LocalPlanner {
 public:
  virtual ~LocalPlanner() = default;
  /// An error (a value) for a goal outside the map, a missing map, or no path.
  virtual Result<LocalPlan> plan(const LocalPlanRequest& request) = 0;
  virtual std::string name() const = 0;
  virtual LocalPlannerStats stats() const { return {}; }
};

/// Throws comap::Exception listing the valid names for an unknown one.
std::unique_ptr<LocalPlanner> make_local_planner(const std::string& name, const LocalPlannerOptions& options);
std::vector<std::string> local_planner_names();

/// A robot's driver: local planner, controller and stuck recovery. After
/// `stuck_after` bumps in a row it turns away (about 90 degrees, to the
/// side its waypoint was not on) and drives on a few steps before planning
/// again, as any practical explorer must. At its goal it turns in place,
/// looking around (a frontier is often behind the camera when the robot
/// gets there), until it is given another goal.
class Navigator {
 public:
  Navigator(std::unique_ptr<LocalPlanner> planner, double controller_threshold_deg, int stuck_after = 3);

  /// The action for this step: kStop when there is no goal or no path
  /// exists (with the reason in last_error()), kTurnLeft at the goal.
  Action next_action(const OccupancyMap& map, const Pose2& pose, bool bumped, const std::optional<Point2>& goal,
                     const std::vector<Point2>& other_robots);

  const std::optional<Point2>& last_waypoint() const { return waypoint_; }
  const std::optional<Error>& last_error() const { return error_; }
  bool recovering() const { return !recovery_.empty(); }
  /// At the goal of the last call (and looking around).
  bool at_goal() const { return at_goal_; }

 private:
  std::unique_ptr<LocalPlanner> planner_;
  double threshold_deg_;
  int stuck_after_;
  int bumps_in_a_row_{0};
  std::vector<Action> recovery_;
  std::optional<Point2> waypoint_;
  std::optional<Error> error_;
  bool at_goal_{false};
};

}  // namespace comap::planning
