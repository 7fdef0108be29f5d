#pragma once
// Minimum-cost assignment of robots to targets (LEMON's network simplex).
// Public so that comap::neural's deterministic policy matches robots to
// frontiers with the same solver as the classic planners.

#include <limits>
#include <vector>

namespace comap::planning {

inline constexpr double kForbidden = std::numeric_limits<double>::infinity();

/// cost[r][t] (kForbidden: not allowed). Each target takes at most
/// capacity[t] robots (1 if capacity is empty). Assigns as many robots as
/// possible, then at least total cost. Returns the target of each robot, or -1.
/// Costs are rounded to 1e-3 (network simplex wants exact integers) and
/// should be >= 0: the cost of leaving a robot out is set above any real
/// assignment assuming non-negative costs.
std::vector<int> min_cost_assignment(const std::vector<std::vector<double>>& cost,
                                     const std::vector<int>& capacity = {});

// The classic planners name these through detail::, as before.
namespace detail {
using planning::kForbidden;
using planning::min_cost_assignment;
}  // namespace detail

}  // namespace comap::planning
