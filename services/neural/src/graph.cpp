#include "comap/neural/graph.hpp"

#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"

namespace comap::neural {

NodeInput node_input(Cell cell, NodeKind kind) {
  // The authors' (idx - sz // 2) / (sz * 0.7) with sz = 120.
  constexpr float kCentre = kPooledSize / 2;
  constexpr float kScale = kPooledSize * 0.7F;
  const bool frontier_like = kind == NodeKind::kFrontier || kind == NodeKind::kHistoryGoal;
  return NodeInput{{(static_cast<float>(cell.row) - kCentre) / kScale, (static_cast<float>(cell.col) - kCentre) / kScale,
                    frontier_like ? 1.0F : 0.0F, frontier_like ? 0.0F : 1.0F}};
}

namespace {

[[noreturn]] void fail(const char* what, const std::string& message) {
  throw Exception(ErrorCode::kInvalidArgument, std::string(what) + ": " + message);
}

void check_cells(const char* what, const char* set, const std::vector<Cell>& cells) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Cell c = cells[i];
    if (c.row < 0 || c.row >= kMaxPooledSide || c.col < 0 || c.col >= kMaxPooledSide)
      fail(what, std::string(set) + " " + std::to_string(i) + " at cell (" + std::to_string(c.row) + ", " +
                     std::to_string(c.col) + ") lies outside the largest pooled map (" +
                     std::to_string(kMaxPooledSide) + " x " + std::to_string(kMaxPooledSide) + ")");
  }
}

}  // namespace

void validate(const Graph& g, const char* what) {
  if (g.robots.empty()) fail(what, "has no robot node (R >= 1 is required)");
  if (g.frontiers.empty()) fail(what, "has no frontier node (F >= 1: each robot's own cell is a candidate)");
  check_cells(what, "robot", g.robots);
  check_cells(what, "frontier", g.frontiers);
  check_cells(what, "history robot", g.history_robots);
  check_cells(what, "history goal", g.history_goals);
  const std::size_t pairs = g.robots.size() * g.frontiers.size();
  const std::string shape = std::to_string(g.robots.size()) + " x " + std::to_string(g.frontiers.size());
  if (g.distance.size() != pairs)
    fail(what, "distance has " + std::to_string(g.distance.size()) + " values, expected R x F = " + shape);
  for (std::size_t i = 0; i < pairs; ++i)
    if (!std::isfinite(g.distance[i]) || g.distance[i] < 0)
      fail(what, "distance of robot " + std::to_string(i / g.frontiers.size()) + " to frontier " +
                     std::to_string(i % g.frontiers.size()) + " is " + std::to_string(g.distance[i]) +
                     ", expected a finite value >= 0 (5 m units)");
  if (!g.outside_window.empty() && g.outside_window.size() != pairs)
    fail(what, "outside_window has " + std::to_string(g.outside_window.size()) +
                   " values, expected none or R x F = " + shape);
}

Graph random_graph(const RandomGraphSpec& spec, std::uint64_t seed) {
  Rng rng(seed);
  std::set<std::pair<int, int>> taken;
  auto distinct_cells = [&](int n) {
    std::vector<Cell> out;
    while (static_cast<int>(out.size()) < n) {
      const Cell c{static_cast<int>(rng.uniform_int(0, kPooledSize - 1)), static_cast<int>(rng.uniform_int(0, kPooledSize - 1))};
      if (taken.insert({c.row, c.col}).second) out.push_back(c);
    }
    return out;
  };
  Graph g;
  g.robots = distinct_cells(spec.robots);
  g.frontiers = distinct_cells(spec.frontiers);
  g.frontiers.insert(g.frontiers.end(), g.robots.begin(), g.robots.end());
  g.history_robots = distinct_cells(spec.history_robots);
  g.history_goals = distinct_cells(spec.history_goals);
  const int R = g.robot_count(), F = g.frontier_count();
  g.distance.resize(static_cast<std::size_t>(R) * F);
  g.outside_window.resize(g.distance.size());
  for (int r = 0; r < R; ++r)
    for (int f = 0; f < F; ++f) {
      const std::size_t i = static_cast<std::size_t>(r) * F + f;
      if (f == spec.frontiers + r) {  // the robot's own cell
        g.distance[i] = 0;
        continue;
      }
      g.distance[i] = static_cast<float>(rng.bernoulli(spec.unreachable_share) ? rng.uniform(2.05, kDistanceCap)
                                                                                 : rng.uniform(0.02, 2.0));
      g.outside_window[i] = rng.bernoulli(spec.outside_share) ? 1 : 0;
    }
  return g;
}

}  // namespace comap::neural
