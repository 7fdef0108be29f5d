#include "comap/planning/assignment.hpp"

#include <lemon/list_graph.h>
#include <lemon/network_simplex.h>

#include <cmath>
#include <cstdint>

namespace comap::planning {

std::vector<int> min_cost_assignment(const std::vector<std::vector<double>>& cost, const std::vector<int>& capacity) {
  const int robots = static_cast<int>(cost.size());
  if (robots == 0) return {};
  const int targets = static_cast<int>(cost[0].size());
  // source -> robot -> target -> sink, plus robot -> sink at a cost above any
  // real assignment, so that every robot is placed (on a target if at all possible).
  lemon::ListDigraph g;
  const auto source = g.addNode(), sink = g.addNode();
  std::vector<lemon::ListDigraph::Node> rn(robots), tn(targets);
  for (auto& n : rn) n = g.addNode();
  for (auto& n : tn) n = g.addNode();
  lemon::ListDigraph::ArcMap<std::int64_t> upper(g), arc_cost(g);
  std::vector<std::vector<std::pair<lemon::ListDigraph::Arc, int>>> robot_arcs(robots);
  double largest = 0;
  for (const auto& row : cost)
    for (double c : row)
      if (std::isfinite(c)) largest = std::max(largest, c);
  // Costs in integer millimetre-like units: network simplex wants exact arithmetic.
  const double scale = 1000.0;
  const std::int64_t unplaced = static_cast<std::int64_t>((largest + 1.0) * scale) * (robots + 1);
  for (int r = 0; r < robots; ++r) {
    auto a = g.addArc(source, rn[r]);
    upper[a] = 1, arc_cost[a] = 0;
    auto u = g.addArc(rn[r], sink);
    upper[u] = 1, arc_cost[u] = unplaced;
    for (int t = 0; t < targets; ++t) {
      if (!std::isfinite(cost[r][t])) continue;
      auto e = g.addArc(rn[r], tn[t]);
      upper[e] = 1, arc_cost[e] = static_cast<std::int64_t>(std::llround(cost[r][t] * scale));
      robot_arcs[r].push_back({e, t});
    }
  }
  for (int t = 0; t < targets; ++t) {
    auto a = g.addArc(tn[t], sink);
    upper[a] = capacity.empty() ? 1 : capacity[t], arc_cost[a] = 0;
  }
  lemon::NetworkSimplex<lemon::ListDigraph, std::int64_t, std::int64_t> ns(g);
  ns.upperMap(upper).costMap(arc_cost).stSupply(source, sink, robots);
  std::vector<int> out(robots, -1);
  if (ns.run() != decltype(ns)::OPTIMAL) return out;
  for (int r = 0; r < robots; ++r)
    for (const auto& [arc, t] : robot_arcs[r])
      if (ns.flow(arc) > 0) out[r] = t;
  return out;
}

}  // namespace comap::planning
