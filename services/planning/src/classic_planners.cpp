// The paper's classic baselines (section 5.2), as it defines them, plus the
// uncoordinated floor "nearest". Distances from robots to frontier nodes are
// geodesic (the per-robot fields of the planning input).
#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include "comap/planning/assignment.hpp"
#include "comap/core/rng.hpp"
#include "comap/planning/fmm.hpp"
#include "comap/planning/global_planner.hpp"

namespace comap::planning {
namespace {

using Matrix = std::vector<std::vector<double>>;

/// Robot-to-node geodesic distances, R x N (kForbidden where unreachable).
Matrix robot_node_distances(const PlanningInput& in) {
  Matrix d(in.robots.size(), std::vector<double>(in.frontiers.nodes.size(), detail::kForbidden));
  for (std::size_t r = 0; r < in.robots.size(); ++r)
    for (std::size_t n = 0; n < in.frontiers.nodes.size(); ++n) {
      const float v = in.distance(r, n);
      if (std::isfinite(v)) d[r][n] = v;
    }
  return d;
}

/// An assignment from chosen node indices (-1: none), with the reasons filled in.
Assignment make_assignment(const PlanningInput& in, const std::vector<int>& node) {
  Assignment a;
  for (std::size_t r = 0; r < in.robots.size(); ++r) {
    a.nodes.push_back(node[r]);
    if (node[r] >= 0) {
      a.goals.push_back(in.frontiers.nodes[node[r]].position);
      a.reasons.emplace_back();
    } else {
      a.goals.push_back(std::nullopt);
      a.reasons.push_back(in.frontiers.nodes.empty() ? "no frontier" : "no reachable frontier");
    }
  }
  return a;
}

int argmin(const std::vector<double>& v, const std::function<bool(int)>& allowed = nullptr) {
  int best = -1;
  for (int i = 0; i < static_cast<int>(v.size()); ++i)
    if (std::isfinite(v[i]) && (!allowed || allowed(i)) && (best < 0 || v[i] < v[best])) best = i;
  return best;
}

/// Robots still without a node take the nearest node nobody has, else the
/// nearest node at all (more robots than nodes).
void give_the_rest_nearest(const Matrix& d, std::vector<int>& node, std::vector<char>& taken) {
  for (std::size_t r = 0; r < node.size(); ++r) {
    if (node[r] >= 0) continue;
    node[r] = argmin(d[r], [&](int n) { return !taken[n]; });
    if (node[r] < 0) node[r] = argmin(d[r]);
    if (node[r] >= 0) taken[node[r]] = 1;
  }
}

/// Orders `stops` into a short open path that starts with the fixed cost
/// `first[s]` of reaching each stop and continues with `between(a, b)`:
/// nearest neighbour, then 2-opt until no move improves it.
std::vector<int> short_open_tour(const std::vector<int>& stops, const std::function<double(int)>& first,
                                 const std::function<double(int, int)>& between) {
  std::vector<int> tour;
  std::vector<char> used(stops.size(), 0);
  for (std::size_t k = 0; k < stops.size(); ++k) {
    int best = -1;
    double best_c = detail::kForbidden;
    for (std::size_t i = 0; i < stops.size(); ++i) {
      if (used[i]) continue;
      const double c = tour.empty() ? first(stops[i]) : between(tour.back(), stops[i]);
      if (best < 0 || c < best_c) best = static_cast<int>(i), best_c = c;
    }
    used[best] = 1;
    tour.push_back(stops[best]);
  }
  // 2-opt on an open path with a fixed start: reverse tour[i..j].
  for (bool improved = true; improved && tour.size() > 2;) {
    improved = false;
    for (std::size_t i = 0; i + 1 < tour.size(); ++i)
      for (std::size_t j = i + 1; j < tour.size(); ++j) {
        const double before = (i == 0 ? first(tour[0]) : between(tour[i - 1], tour[i])) +
                              (j + 1 < tour.size() ? between(tour[j], tour[j + 1]) : 0.0);
        const double after = (i == 0 ? first(tour[j]) : between(tour[i - 1], tour[j])) +
                             (j + 1 < tour.size() ? between(tour[i], tour[j + 1]) : 0.0);
        if (after + 1e-9 < before) {
          std::reverse(tour.begin() + static_cast<std::ptrdiff_t>(i), tour.begin() + static_cast<std::ptrdiff_t>(j) + 1);
          improved = true;
        }
      }
  }
  return tour;
}

double euclid(const PlanningInput& in, int a, int b) {
  return (in.frontiers.nodes[a].position - in.frontiers.nodes[b].position).norm();
}

// ---- nearest: no coordination, the floor ------------------------------------
class Nearest final : public GlobalPlanner {
 public:
  std::string name() const override { return "nearest"; }
  Assignment plan(const PlanningInput& in) const override {
    const Matrix d = robot_node_distances(in);
    std::vector<int> node(in.robots.size(), -1);
    for (std::size_t r = 0; r < d.size(); ++r) node[r] = argmin(d[r]);
    return make_assignment(in, node);
  }
};

// ---- greedy: frontiers handed to robots by geodesic distance ---------------
// Each node goes to the robot nearest to it; each robot goes to the closest
// of its own. A robot that owns none takes the closest node no one targets.
class Greedy final : public GlobalPlanner {
 public:
  std::string name() const override { return "greedy"; }
  Assignment plan(const PlanningInput& in) const override {
    const Matrix d = robot_node_distances(in);
    const std::size_t R = in.robots.size(), N = in.frontiers.nodes.size();
    std::vector<int> owner(N, -1);
    for (std::size_t n = 0; n < N; ++n) {
      double best = detail::kForbidden;
      for (std::size_t r = 0; r < R; ++r)
        if (d[r][n] < best) best = d[r][n], owner[n] = static_cast<int>(r);
    }
    std::vector<int> node(R, -1);
    std::vector<char> taken(N, 0);
    for (std::size_t r = 0; r < R; ++r) {
      node[r] = argmin(d[r], [&](int n) { return owner[n] == static_cast<int>(r); });
      if (node[r] >= 0) taken[node[r]] = 1;
    }
    give_the_rest_nearest(d, node, taken);
    return make_assignment(in, node);
  }
};

// ---- VorSEG: robots matched to frontier segments ----------------------------
// The frontier is segmented into its connected pieces (the boundary of each
// unexplored region, as a Voronoi segmentation of the free space cuts it at
// rooms and doors); robots are matched one to a segment by minimum total
// geodesic distance, and each sweeps its segment greedily, nearest node first.
// Robots beyond the number of segments share the nearest segment with nodes left.
class VorSeg final : public GlobalPlanner {
 public:
  std::string name() const override { return "vorseg"; }
  Assignment plan(const PlanningInput& in) const override {
    const Matrix d = robot_node_distances(in);
    const std::size_t R = in.robots.size(), C = in.frontiers.clusters.size();
    std::vector<std::vector<int>> members(C);
    for (std::size_t n = 0; n < in.frontiers.nodes.size(); ++n) members[in.frontiers.nodes[n].cluster].push_back(static_cast<int>(n));
    Matrix cost(R, std::vector<double>(C, detail::kForbidden));
    for (std::size_t r = 0; r < R; ++r)
      for (std::size_t c = 0; c < C; ++c)
        for (int n : members[c]) cost[r][c] = std::min(cost[r][c], d[r][n]);
    std::vector<int> segment = detail::min_cost_assignment(cost);
    std::vector<int> node(R, -1);
    std::vector<char> taken(in.frontiers.nodes.size(), 0);
    auto sweep = [&](std::size_t r, int c) {
      node[r] = argmin(d[r], [&](int n) { return in.frontiers.nodes[n].cluster == c && !taken[n]; });
      if (node[r] >= 0) taken[node[r]] = 1;
    };
    for (std::size_t r = 0; r < R; ++r)
      if (segment[r] >= 0) sweep(r, segment[r]);
    for (std::size_t r = 0; r < R; ++r) {
      if (node[r] >= 0) continue;
      // The nearest segment that still has an untaken node, else the nearest node.
      node[r] = argmin(d[r], [&](int n) { return !taken[n]; });
      if (node[r] >= 0) sweep(r, in.frontiers.nodes[node[r]].cluster);
      else node[r] = argmin(d[r]);
    }
    return make_assignment(in, node);
  }
};

// ---- CoScan: k-means, optimal mass transport, shortest tours -----------------
class CoScan final : public GlobalPlanner {
 public:
  std::string name() const override { return "coscan"; }
  Assignment plan(const PlanningInput& in) const override {
    const Matrix d = robot_node_distances(in);
    const std::size_t R = in.robots.size(), N = in.frontiers.nodes.size();
    std::vector<int> node(R, -1);
    if (N == 0 || R == 0) return make_assignment(in, node);
    const std::vector<int> label = kmeans(in, std::min(R, N));
    const std::size_t K = std::min(R, N);
    std::vector<std::vector<int>> members(K);
    for (std::size_t n = 0; n < N; ++n) members[label[n]].push_back(static_cast<int>(n));
    // Transport: robots to clusters at the mean geodesic distance to their nodes.
    Matrix cost(R, std::vector<double>(K, detail::kForbidden));
    for (std::size_t r = 0; r < R; ++r)
      for (std::size_t k = 0; k < K; ++k) {
        double sum = 0;
        int reachable = 0;
        for (int n : members[k])
          if (std::isfinite(d[r][n])) sum += d[r][n], ++reachable;
        if (reachable) cost[r][k] = sum / reachable;
      }
    std::vector<int> cluster = detail::min_cost_assignment(cost);
    std::vector<char> taken(N, 0);
    for (std::size_t r = 0; r < R; ++r) {
      if (cluster[r] < 0) continue;
      std::vector<int> stops;
      for (int n : members[cluster[r]])
        if (std::isfinite(d[r][n])) stops.push_back(n);
      const auto tour = short_open_tour(stops, [&](int n) { return d[r][n]; },
                                        [&](int a, int b) { return euclid(in, a, b); });
      node[r] = tour.front();
      taken[node[r]] = 1;
    }
    give_the_rest_nearest(d, node, taken);  // more robots than clusters, or unreachable ones
    return make_assignment(in, node);
  }

 private:
  /// k-means++ seeded from the episode's seed and the cycle; Lloyd iterations;
  /// an emptied cluster is reseeded at the node farthest from its centre.
  std::vector<int> kmeans(const PlanningInput& in, std::size_t k) const {
    const auto& nodes = in.frontiers.nodes;
    const std::size_t N = nodes.size();
    Rng rng = Rng(in.seed).fork(static_cast<std::uint64_t>(in.cycle));
    std::vector<Point2> centre{nodes[rng.uniform_int(0, static_cast<std::int64_t>(N) - 1)].position};
    std::vector<double> best(N);
    while (centre.size() < k) {
      double total = 0;
      for (std::size_t n = 0; n < N; ++n) {
        best[n] = 1e18;
        for (const Point2& c : centre) best[n] = std::min(best[n], std::pow((nodes[n].position - c).norm(), 2));
        total += best[n];
      }
      double pick = rng.uniform() * total;
      std::size_t chosen = N - 1;
      for (std::size_t n = 0; n < N; ++n)
        if ((pick -= best[n]) <= 0) {
          chosen = n;
          break;
        }
      centre.push_back(nodes[chosen].position);
    }
    std::vector<int> label(N, 0);
    for (int iter = 0; iter < 25; ++iter) {
      bool changed = false;
      for (std::size_t n = 0; n < N; ++n) {
        int l = 0;
        for (std::size_t c = 1; c < k; ++c)
          if ((nodes[n].position - centre[c]).norm() < (nodes[n].position - centre[l]).norm()) l = static_cast<int>(c);
        changed |= l != label[n];
        label[n] = l;
      }
      std::vector<Point2> sum(k);
      std::vector<int> count(k, 0);
      for (std::size_t n = 0; n < N; ++n) sum[label[n]] = sum[label[n]] + nodes[n].position, ++count[label[n]];
      for (std::size_t c = 0; c < k; ++c) {
        if (count[c]) {
          centre[c] = (1.0 / count[c]) * sum[c];
          continue;
        }
        std::size_t far = 0;
        for (std::size_t n = 1; n < N; ++n)
          if ((nodes[n].position - centre[label[n]]).norm() > (nodes[far].position - centre[label[far]]).norm()) far = n;
        centre[c] = nodes[far].position;
        label[far] = static_cast<int>(c);
        changed = true;
      }
      if (!changed && iter > 0) break;
    }
    return label;
  }

};

// ---- mTSP: tours over the frontier graph -------------------------------------
// The graph: one stop per frontier segment (its node nearest the segment's
// centroid; the largest max(2R, 16) segments), weighted by geodesic distance (robot to stop from the robots'
// fields, stop to stop by fast marching on the map pooled to 40 cm). Every
// robot first takes its nearest free stop, the rest are inserted where they
// lengthen the longest tour least, and each tour is improved by 2-opt. Each
// robot goes to the first stop of its tour.
class Mtsp final : public GlobalPlanner {
 public:
  std::string name() const override { return "mtsp"; }
  Assignment plan(const PlanningInput& in) const override {
    const Matrix d = robot_node_distances(in);
    const std::size_t R = in.robots.size();
    // Stops: per segment the node nearest its centroid, for the largest
    // segments (at most max(2R, 16) of them, so that the graph stays small);
    // then more nodes while there are fewer stops than robots.
    std::vector<std::size_t> by_size(in.frontiers.clusters.size());
    std::iota(by_size.begin(), by_size.end(), 0);
    std::stable_sort(by_size.begin(), by_size.end(), [&](std::size_t a, std::size_t b) {
      return in.frontiers.clusters[a].size > in.frontiers.clusters[b].size;
    });
    by_size.resize(std::min(by_size.size(), std::max<std::size_t>(2 * R, 16)));
    std::vector<int> stops;
    for (const std::size_t c : by_size) {
      int best = -1;
      for (std::size_t n = 0; n < in.frontiers.nodes.size(); ++n)
        if (in.frontiers.nodes[n].cluster == static_cast<int>(c) &&
            (best < 0 || (in.frontiers.nodes[n].position - in.frontiers.clusters[c].centroid).norm() <
                             (in.frontiers.nodes[best].position - in.frontiers.clusters[c].centroid).norm()))
          best = static_cast<int>(n);
      if (best >= 0) stops.push_back(best);
    }
    for (std::size_t n = 0; stops.size() < std::min(R, in.frontiers.nodes.size()) && n < in.frontiers.nodes.size(); ++n)
      if (std::find(stops.begin(), stops.end(), static_cast<int>(n)) == stops.end()) stops.push_back(static_cast<int>(n));
    const Matrix between = stop_distances(in, stops);

    const std::size_t S = stops.size();
    std::vector<std::vector<int>> tours(R);  // indices into stops
    std::vector<double> length(R, 0.0);
    std::vector<char> placed(S, 0);
    auto leg = [&](std::size_t r, const std::vector<int>& t, std::size_t k) {
      return k == 0 ? d[r][stops[t[0]]] : between[t[k - 1]][t[k]];
    };
    auto tour_length = [&](std::size_t r, const std::vector<int>& t) {
      double sum = 0;
      for (std::size_t k = 0; k < t.size(); ++k) sum += leg(r, t, k);
      return sum;
    };
    // Seeds: in order of distance, every robot its nearest free stop.
    std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
    for (std::size_t r = 0; r < R; ++r)
      for (std::size_t s = 0; s < S; ++s)
        if (std::isfinite(d[r][stops[s]])) pairs.push_back({d[r][stops[s]], r, s});
    std::sort(pairs.begin(), pairs.end());
    for (const auto& [c, r, s] : pairs)
      if (tours[r].empty() && !placed[s]) tours[r].push_back(static_cast<int>(s)), placed[s] = 1, length[r] = c;
    // Insertion: the stop and place that keep the longest tour shortest.
    for (;;) {
      double best_max = detail::kForbidden, best_add = detail::kForbidden;
      std::size_t br = 0, bs = 0, bpos = 0;
      for (std::size_t s = 0; s < S; ++s) {
        if (placed[s]) continue;
        for (std::size_t r = 0; r < R; ++r) {
          if (!std::isfinite(d[r][stops[s]]) || tours[r].empty()) continue;
          for (std::size_t pos = 1; pos <= tours[r].size(); ++pos) {
            std::vector<int> t = tours[r];
            t.insert(t.begin() + static_cast<std::ptrdiff_t>(pos), static_cast<int>(s));
            const double len = tour_length(r, t);
            if (!std::isfinite(len)) continue;
            double worst = len;
            for (std::size_t o = 0; o < R; ++o)
              if (o != r) worst = std::max(worst, length[o]);
            if (worst < best_max - 1e-9 || (worst < best_max + 1e-9 && len - length[r] < best_add))
              best_max = worst, best_add = len - length[r], br = r, bs = s, bpos = pos;
          }
        }
      }
      if (!std::isfinite(best_max)) break;
      tours[br].insert(tours[br].begin() + static_cast<std::ptrdiff_t>(bpos), static_cast<int>(bs));
      placed[bs] = 1;
      length[br] = tour_length(br, tours[br]);
    }
    std::vector<int> node(R, -1);
    std::vector<char> taken(in.frontiers.nodes.size(), 0);
    for (std::size_t r = 0; r < R; ++r) {
      if (tours[r].empty()) continue;
      std::vector<int> ids(tours[r]);
      const auto t = short_open_tour(ids, [&](int s) { return d[r][stops[s]]; },
                                     [&](int a, int b) { return between[a][b]; });
      node[r] = stops[t.front()];
      taken[node[r]] = 1;
    }
    give_the_rest_nearest(d, node, taken);
    return make_assignment(in, node);
  }

 private:
  /// Geodesic distances between stops: fast marching from each stop on the
  /// body-passable map pooled 4 x 4 (a pooled cell is open if any of its cells is).
  Matrix stop_distances(const PlanningInput& in, const std::vector<int>& stops) const {
    const std::size_t S = stops.size();
    Matrix out(S, std::vector<double>(S, detail::kForbidden));
    if (S == 0) return out;
    const auto& g = in.static_map.geometry();
    const GridMap<std::uint8_t>& passable = in.passable;
    constexpr int kPool = 4;
    GridMap<std::uint8_t> pooled(GridGeometry{(g.width + kPool - 1) / kPool, (g.height + kPool - 1) / kPool,
                                              g.resolution * kPool, g.origin},
                                 0);
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        if (passable(x, y)) pooled(x / kPool, y / kPool) = 1;
    FastMarching fm;  // scratch of this call: the planner itself stays const and shareable
    GridMap<float> field;
    for (std::size_t a = 0; a < S; ++a) {
      const Cell c = in.frontiers.nodes[stops[a]].cell;
      fm.solve(pooled, {{c.x / kPool, c.y / kPool}}, field);
      for (std::size_t b = 0; b < S; ++b) {
        const Cell e = in.frontiers.nodes[stops[b]].cell;
        const float v = field(e.x / kPool, e.y / kPool);
        out[a][b] = a == b ? 0.0 : std::isfinite(v) ? v : euclid(in, stops[a], stops[b]) * 10.0;
      }
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<GlobalPlanner> make_nearest_planner() { return std::make_unique<Nearest>(); }
std::unique_ptr<GlobalPlanner> make_greedy_planner() { return std::make_unique<Greedy>(); }
std::unique_ptr<GlobalPlanner> make_vorseg_planner() { return std::make_unique<VorSeg>(); }
std::unique_ptr<GlobalPlanner> make_mtsp_planner() { return std::make_unique<Mtsp>(); }
std::unique_ptr<GlobalPlanner> make_coscan_planner() { return std::make_unique<CoScan>(); }

}  // namespace comap::planning
