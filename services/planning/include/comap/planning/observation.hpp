#pragma once
// The learned planner's observation (NeuralCoMapping; ../shared/NEURAL.md,
// "Observation"), built once per decision from the PlanningInput and shared
// by every consumer: the actor's graph (nodes, features, robot-frontier
// distances and masks) and the critic's pooled channels.
//
// Plain arrays only: no libtorch, no DDS. The pooled grids are GridMaps with
// their own geometry (the map's origin, `pool` times its resolution), so a
// pooled cell maps back to the world like any other grid.
//
// Conventions, where the authors' code and comap's frames meet:
// - "row" is the pooled y index and "col" the pooled x index (comap stores
//   grids row-major as y * width + x, like the authors' image arrays).
// - The node order is row-major over pooled cells (y, then x) for the
//   frontier, history-robot and history-goal sets; robots keep the input's
//   order. Distances, masks and goal decoding all use that one order.
// - A robot's own cell counts as a frontier cell in the distance field, so
//   the robot nodes that every robot adds to the frontier set have distances
//   (0 to themselves, geodesic to the others); NEURAL.md is silent on it.

#include <array>
#include <cstdint>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/grid_map.hpp"
#include "comap/planning/global_planner.hpp"

namespace comap::planning {

struct ObservationOptions {
  int pool{4};                       ///< max-pool factor (480 x 480 at 10 cm -> 120 x 120 at 40 cm)
  double obstacle_dilation_m{0.2};   ///< the obstacle channel's dilation (a disc, skimage's disk())
  double distance_unit_m{5.0};       ///< distances are in these units (0.02 per 10 cm cell)
  float distance_cap{4.0f};          ///< obstacles, unreachable and non-frontier cells read this; the cap after pooling
  float reachable_within{2.0f};      ///< a pair farther than this (units: 10 m) is unreachable
  double window_m{24.0};             ///< side of the square window around a robot outside which frontiers are masked
  /// Eq. 7 on the distance fields (the paper's ablation removes it).
  bool obstacle_resistance{true};
  double epsilon{0.001}, tau{4.0}, lambda_o{0.25};

  /// From the config: eq. 7 from planning.obstacle_resistance and fmm_*, the
  /// reachability limit from planning.frontier_max_distance_m.
  static ObservationOptions from(const Config& c);
};

/// The farthest geodesic distance (metres) make_observation reads from a
/// robot's field: beyond it a cell reads distance_cap whatever its distance,
/// since eq. 7's divisor is at most epsilon + tau x lambda_o.
float field_horizon_m(const ObservationOptions& options);

/// What the planning input does not carry: the robots' trajectories, and for
/// the critic the ground truth.
struct ObservationExtras {
  /// 1 where a robot has been (every step, not only at planning cycles), on
  /// the map's grid; empty for none. mark_trajectory fills one.
  GridMap<std::uint8_t> trajectory;
  /// Privileged (the critic only): the scene's explorable floor, on a grid of
  /// the map's resolution whose origin lies a whole number of cells from the
  /// map's (Scene::explorable on Scene::grid is such a grid); none leaves the
  /// channel empty.
  const GridMap<std::uint8_t>* explorable{nullptr};
};

/// Marks the cells a robot's centre passes moving from `from` to `to` (a
/// straight segment, sampled at a quarter cell) in `trajectory`, which must
/// have the map's geometry. Points off the grid are skipped.
void mark_trajectory(GridMap<std::uint8_t>& trajectory, Point2 from, Point2 to);

enum class NodeKind : std::uint8_t { kFrontier, kRobot, kHistoryRobot, kHistoryGoal };

struct ObservationNode {
  NodeKind kind{NodeKind::kFrontier};
  Cell cell;          ///< pooled cell
  /// For frontier nodes, the PlanningInput frontier node in this pooled cell
  /// (-1 for a cell that is a frontier only because a robot stands in it).
  int frontier{-1};
  /// (row - 60) / 84, (col - 60) / 84, then the type: [1, 0] for frontier
  /// and history-goal nodes, [0, 1] for robot and history-robot nodes.
  std::array<float, 4> features{};
};

struct Observation {
  GridGeometry pooled;  ///< the geometry every channel shares

  // The pooled channels (0 or 1).
  GridMap<float> obstacle;       ///< occupied cells of the static map, dilated, max-pooled
  GridMap<float> frontier;       ///< frontier nodes' cells plus every robot's own cell
  GridMap<float> robots;         ///< the robots' cells now
  GridMap<float> trajectory;     ///< ObservationExtras::trajectory, max-pooled
  GridMap<float> explored;       ///< explored cells, max-pooled
  GridMap<float> explorable;     ///< ground truth for the critic (zeros without ObservationExtras::explorable)
  GridMap<float> history_robots; ///< robot cells at earlier cycles (robots that left included), minus the cells of `robots`
  GridMap<float> history_goals;  ///< every goal chosen so far this episode

  // The graph, in the order stated above.
  std::vector<ObservationNode> frontier_nodes;       ///< F >= 1 whenever there is a robot
  std::vector<ObservationNode> robot_nodes;          ///< R, input order
  std::vector<ObservationNode> history_robot_nodes;  ///< P
  std::vector<ObservationNode> history_goal_nodes;   ///< G

  /// Per robot, its geodesic field in distance units, frontier cells only
  /// (others read distance_cap), min-pooled and capped: R grids of `pooled`.
  std::vector<GridMap<float>> distance_fields;
  /// R x F, row-major: distance_fields[r] at frontier node f's cell.
  std::vector<float> distances;
  /// R x F: distances > reachable_within (10 m geodesic).
  std::vector<std::uint8_t> unreachable;
  /// R x F: the node lies outside the robot's window (|drow| or |dcol| more
  /// than half the window's side).
  std::vector<std::uint8_t> outside_window;

  std::size_t robot_count() const { return robot_nodes.size(); }
  std::size_t frontier_count() const { return frontier_nodes.size(); }
  float distance(std::size_t r, std::size_t f) const { return distances[r * frontier_count() + f]; }

  /// The full-resolution goal of a pooled cell: its cell x pool + pool / 2 (the
  /// authors' "x 4 + 2"), clamped to the map, as a world point.
  Point2 goal_of(const GridGeometry& map, Cell pooled_cell) const;
};

/// Builds the observation. The robots' fields are the input's (computed once
/// by prepare_planning_input); eq. 7's D_o is taken at frontier cells only.
/// Throws comap::Exception for a trajectory grid or an explorable grid that
/// does not fit the map, or a pool below 1.
Observation make_observation(const PlanningInput& input, const ObservationExtras& extras = {},
                             const ObservationOptions& options = {});

}  // namespace comap::planning
