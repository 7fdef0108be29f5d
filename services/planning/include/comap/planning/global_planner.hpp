#pragma once
// Global planning: every global_period_steps steps, each robot is given a
// frontier to go to (paper 4.2, 5.2). Every planner, classic or learned,
// implements GlobalPlanner and registers a factory by name; one conformance
// suite runs over all of them (tests/unit/planning).
//
// A planner is const and keeps no state between plans: its randomness comes
// from the input (the episode's seed and the cycle), so one instance, a
// policy being trained say, can serve many environments on many threads and
// give each the results it would get from a planner of its own.
//
// The input carries what the learned planner needs as well (NEURAL.md): the
// map, the robots, their positions at earlier planning cycles and the earlier
// goals, the frontier nodes, and one geodesic distance field per robot,
// computed once per cycle by prepare_planning_input and shared by every
// consumer.

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/occupancy_map.hpp"
#include "comap/mapping/frontiers.hpp"

namespace comap::planning {

struct RobotInput {
  RobotId id;
  Pose2 pose;
};

struct PlanningInput {
  OccupancyMap map;                       ///< the fused map, robots in it
  OccupancyMap static_map;                ///< the same with the robots' cells open
  std::vector<RobotInput> robots;
  std::vector<std::vector<Point2>> past_positions;  ///< per robot, at earlier cycles (oldest first)
  std::vector<Point2> departed_positions; ///< of the robots that left, at the cycles they were in
  std::vector<Point2> past_goals;         ///< every goal chosen so far this episode
  mapping::Frontiers frontiers;           ///< from static_map
  GridMap<std::uint8_t> passable;         ///< where a body's centre may go in static_map (unknown passable
                                          ///< within 2 m of the explored part's bounding box)
  /// Per robot (same order as robots): geodesic distance in metres from the
  /// robot over the cells its body may reach, unknown counted passable (the
  /// termination criterion's convention). Other robots do not block: they move.
  std::vector<GridMap<float>> robot_fields;
  double robot_radius_m{0.18};
  int cycle{0};
  std::uint64_t seed{1};                  ///< the episode's: with `cycle`, the source of a planner's randomness

  /// Geodesic distance from robot r to frontier node n (kUnreachable if none).
  float distance(std::size_t r, std::size_t n) const;
  /// True when some robot can reach some frontier node (paper's termination test).
  bool any_frontier_reachable() const;
};

struct PrepareOptions {
  double robot_radius_m{0.18};
  MappingConfig mapping;
  /// Frontier nodes within excluded_radius_m of these points are left out
  /// (goals the fleet gave up on: frontiers that cannot be seen from where a
  /// robot can go).
  std::vector<Point2> excluded;
  double excluded_radius_m{0.5};
  /// The fields are marched this far (metres), no farther, for a planner
  /// that reads no distance beyond it (GlobalPlanner::field_horizon_m);
  /// farther cells read kUnreachable. A robot with no frontier node within
  /// it gets its whole field, so whether a robot (and the fleet) can reach a
  /// frontier is answered as with whole fields.
  float field_horizon_m{std::numeric_limits<float>::infinity()};
};

/// Builds the input from the fused map and the robots: frontiers on the map
/// with the robots' cells opened, and one distance field per robot.
PlanningInput prepare_planning_input(const OccupancyMap& fused, std::vector<RobotInput> robots,
                                     const PrepareOptions& options = {});

/// Per robot (input order): the goal, or none with the reason.
struct Assignment {
  std::vector<std::optional<Point2>> goals;
  std::vector<int> nodes;            ///< the frontier node index of each goal, -1 for none
  std::vector<std::string> reasons;  ///< empty for robots with a goal
};

/// What a planner promises, so the conformance suite and the episode tests
/// know what to check.
struct PlannerTraits {
  bool coordinates{true};  ///< distinct goals whenever there are at least as many frontier nodes as robots
  bool needs_weights{false};  ///< its quality comes from a trained model: untrained, it need not explore well
  bool stochastic{false};     ///< draws at random (from the input's seed and cycle)
};

class GlobalPlanner {
 public:
  virtual ~GlobalPlanner() = default;
  virtual std::string name() const = 0;
  /// A goal for every robot that can reach a frontier node. Deterministic for
  /// a given input (its seed and cycle included). Zero frontier nodes give no
  /// goals, each with its reason. Safe to call from several threads at once.
  virtual Assignment plan(const PlanningInput& input) const = 0;
  /// One plan per input, in order: a learned planner overrides it to serve
  /// every waiting environment with one batched forward pass.
  virtual std::vector<Assignment> plan_all(const std::vector<const PlanningInput*>& inputs) const;
  /// The farthest geodesic distance (metres) a plan of this planner reads
  /// from the robots' fields (PrepareOptions::field_horizon_m): infinite for
  /// one that compares every robot with every frontier node.
  virtual float field_horizon_m() const { return std::numeric_limits<float>::infinity(); }
  /// True for a planner of the decentralised kind (ANS-DeCen): each robot
  /// plans alone on the map it built from its own frames, knowing nothing of
  /// the others. An episode then keeps a map and a fleet planner per robot
  /// and hands it one input per robot, that robot alone in it.
  virtual bool decentralised() const { return false; }
};

/// Builds a planner from the run's config (its planning section, its seed).
using GlobalPlannerFactory = std::function<std::unique_ptr<GlobalPlanner>(const Config&)>;

/// Adds a planner to the registry; a name registered twice is an error
/// (comap::Exception). The classic planners are there from the start.
void register_global_planner(const std::string& name, PlannerTraits traits, GlobalPlannerFactory factory);
/// Every registered name, in the order registered ("nearest", "greedy",
/// "vorseg", "mtsp", "coscan", then the others).
std::vector<std::string> global_planner_names();
/// What the planner registered under this name promises. Throws
/// comap::Exception listing the valid names for an unknown one.
PlannerTraits global_planner_traits(const std::string& name);
/// Throws comap::Exception listing the valid names for an unknown one.
std::unique_ptr<GlobalPlanner> make_global_planner(const std::string& name, const Config& config = {});

}  // namespace comap::planning
