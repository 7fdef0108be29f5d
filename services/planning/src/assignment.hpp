#pragma once
// Minimum-cost assignment of robots to targets (LEMON's network simplex).
// Internal to comap::planning.

#include <limits>
#include <vector>

namespace comap::planning::detail {

inline constexpr double kForbidden = std::numeric_limits<double>::infinity();

/// cost[r][t] (kForbidden: not allowed). Each target takes at most
/// capacity[t] robots (1 if capacity is empty). Assigns as many robots as
/// possible, then at least total cost. Returns the target of each robot, or -1.
std::vector<int> min_cost_assignment(const std::vector<std::vector<double>>& cost,
                                     const std::vector<int>& capacity = {});

}  // namespace comap::planning::detail
