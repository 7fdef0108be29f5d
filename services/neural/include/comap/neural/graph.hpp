#pragma once
// The robot-frontier graph of one planning cycle, as plain vectors (no
// libtorch here: an adapter from the map can fill it without compiling torch).
// Layout and values follow NEURAL.md "Observation": cells of the 120 x 120
// pooled map (40 cm cells), robot-frontier distances in units of 5 m capped
// at 4, a pair farther than 2 (10 m) unreachable.

#include <cstdint>
#include <vector>

namespace comap::neural {

/// Side of the paper's pooled map (480 / 4): the critic's input, and the
/// centre and scale of the node coordinates.
inline constexpr int kPooledSize = 120;
/// A larger map (comap fits maps up to 2048 cells a side to the scene) gives
/// more pooled cells; node coordinates then reach beyond [-0.7, 0.7].
inline constexpr int kMaxPooledSide = 2048 / 4;
/// Distances are capped here (the authors set obstacles, unreachable and
/// non-frontier cells to 4 before pooling).
inline constexpr float kDistanceCap = 4.0F;
/// A robot-frontier distance above this (10 m) marks the pair unreachable.
inline constexpr float kUnreachableDistance = 2.0F;

/// A cell of the pooled map: row and column in [0, kMaxPooledSide).
struct Cell {
  int row{0};
  int col{0};
};

/// The node kinds; the network sees them as a two-bit type.
enum class NodeKind { kRobot, kFrontier, kHistoryRobot, kHistoryGoal };

/// The 4 input values of a node: row and column as (idx - 60) / 84, then the
/// type bits [frontier-like, robot-like] ([1, 0] for frontier and history-goal
/// nodes, [0, 1] for robot and history-robot nodes).
struct NodeInput {
  float values[4]{};
};
NodeInput node_input(Cell cell, NodeKind kind);

/// One graph. Node order is the caller's and is kept everywhere (distances,
/// masks, the network's output rows and columns, the chosen actions): use one
/// order for the observation, action decoding and PPO re-evaluation.
struct Graph {
  std::vector<Cell> robots;          ///< R >= 1
  std::vector<Cell> frontiers;       ///< F >= 1; includes each robot's own cell as a candidate
  std::vector<Cell> history_robots;  ///< P >= 0: robot cells at earlier planning cycles
  std::vector<Cell> history_goals;   ///< G >= 0: goals chosen so far in the episode
  /// R x F row-major (robot r, frontier f at r * F + f): geodesic distance in
  /// units of 5 m, >= 0; values above kDistanceCap are capped.
  std::vector<float> distance;
  /// R x F row-major: 1 where the frontier lies outside the robot's 24 m
  /// window; empty means every frontier is inside every window.
  std::vector<std::uint8_t> outside_window;

  int robot_count() const { return static_cast<int>(robots.size()); }
  int frontier_count() const { return static_cast<int>(frontiers.size()); }
};

/// Throws comap::Exception (kInvalidArgument) naming `what` (for example
/// "graph 3") and the first bad field: no robot or no frontier, a cell outside
/// the pooled map, a distance matrix of the wrong size, a negative or
/// non-finite distance, a window mask of the wrong size.
void validate(const Graph& graph, const char* what = "graph");

/// Whether robot r and frontier f are too far apart (distance > 2).
inline bool unreachable(const Graph& g, int r, int f) {
  return g.distance[static_cast<std::size_t>(r) * g.frontiers.size() + f] > kUnreachableDistance;
}
inline bool outside_window(const Graph& g, int r, int f) {
  return !g.outside_window.empty() && g.outside_window[static_cast<std::size_t>(r) * g.frontiers.size() + f] != 0;
}

/// Sizes of a synthetic graph.
struct RandomGraphSpec {
  int robots{3};
  int frontiers{100};  ///< besides the robots' own cells, which are added
  int history_robots{6};
  int history_goals{6};
  double unreachable_share{0.2};  ///< pairs given a distance in (2, 4]
  double outside_share{0.1};      ///< pairs marked outside the window
};

/// A seeded synthetic graph for tests and benchmarks: random distinct cells,
/// the robots' own cells appended to the frontiers (distance 0 to their own
/// robot), random distances and masks in the given shares.
Graph random_graph(const RandomGraphSpec& spec, std::uint64_t seed);

}  // namespace comap::neural
