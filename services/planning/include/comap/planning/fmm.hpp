#pragma once
// Geodesic distance fields on the occupancy grid, by the fast marching method.
//
// The update is scikit-fmm's (the authors' planner calls it): second-order
// upwind differences on the axis neighbours, first order where the second
// cell out is not frozen or not smaller. The queue is an untidy bucket queue
// (Yatziv, Bartesaghi and Sapiro, 2006): cells freeze in buckets a quarter
// of a cell wide instead of in exact order, which makes the march linear in
// the number of cells; each cell is solved once, when its bucket comes
// (docs/planning.md compares it with scikit-fmm). Distances are in metres;
// cells that cannot be reached read kUnreachable.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "comap/core/grid_map.hpp"
#include "comap/core/occupancy_map.hpp"

namespace comap::planning {

inline constexpr float kUnreachable = std::numeric_limits<float>::infinity();

/// A reusable solver: it keeps its buffers between calls. Not thread-safe;
/// use one per thread.
class FastMarching {
 public:
  /// Distances from `sources` through cells where `passable` is nonzero. A
  /// source on an impassable cell still spreads into its passable
  /// neighbours (a robot may stand on an inflated cell). The march stops past
  /// `max_distance_m`; farther cells read kUnreachable.
  void solve(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources, GridMap<float>& out,
             float max_distance_m = kUnreachable);

  GridMap<float> solve(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources,
                       float max_distance_m = kUnreachable) {
    GridMap<float> out;
    solve(passable, sources, out, max_distance_m);
    return out;
  }

  /// solve() that stops as soon as every target the march can freeze (a
  /// passable cell or a source) is frozen. Every cell it froze holds solve()'s
  /// value bit for bit: a cell's value is computed from cells frozen before
  /// it, in the same order, and stopping only leaves later cells out; those
  /// read kUnreachable. Returns true when the march ran out of cells first:
  /// then `out` equals solve()'s everywhere, and a cell it left unreachable
  /// is unreachable. Targets off the grid or on blocked cells are not waited
  /// for (a target no path reaches makes the march run to its end).
  bool solve_until(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources,
                   const std::vector<Cell>& targets, GridMap<float>& out);

 private:
  bool march(const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources, GridMap<float>& out,
             float max_distance_m, const std::vector<Cell>* targets);
  void write_out(GridMap<float>& out, int x0, int y0, int w, int h, int pw, float max_distance_m) const;

  struct Node {
    float value;        // the frozen distance in cells
    std::int32_t key;   // the bucket it waits in
  };

  std::vector<std::uint8_t> target_;  // over the same padded box: 1 on targets not yet frozen
  std::vector<Node> nodes_;  // over the bounding box, padded by blocked cells
  struct Bucket {
    std::vector<std::uint32_t> slots;  // grown, never shrunk: the first `size` are queued cells
    std::size_t size = 0;
  };
  std::vector<Bucket> buckets_;
};

/// Where a robot's centre may go: a disc of `robot_radius_m` around the cell's
/// centre touches no occupied cell and, unless `unknown_passable`, the cell
/// is explored.
struct PassableOptions {
  double robot_radius_m{0.18};
  bool unknown_passable{true};
};
GridMap<std::uint8_t> passable_cells(const OccupancyMap& map, const PassableOptions& options = {});

/// D_o of eq. 7 at one cell: the Euclidean distance in cells from `c` to the
/// nearest occupied cell (centre to centre), capped at `cap_cells`; cells off
/// the map are not obstacles. The one definition of D_o: the local planner
/// takes it at its candidate cells, obstacle_distance_cells at every cell.
double obstacle_distance_at(const OccupancyMap& map, Cell c, double cap_cells);

/// obstacle_distance_at for every cell of the map.
GridMap<float> obstacle_distance_cells(const OccupancyMap& map, float cap_cells);

/// Eq. 7 of the paper for one value: d / (epsilon + min(tau, d_o) * lambda_o), d_o in cells.
inline double obstacle_resistance(double d, double d_o, double epsilon, double tau, double lambda_o) {
  return d / (epsilon + std::min(tau, d_o) * lambda_o);
}

/// Eq. 7 of the paper, in place: D <- D / (epsilon + min(tau, D_o) * lambda_o),
/// with D_o in cells. Amplifies distances near obstacles so that paths keep off them.
void apply_obstacle_resistance(GridMap<float>& field, const GridMap<float>& obstacle_distance, double epsilon,
                               double tau, double lambda_o);

}  // namespace comap::planning
