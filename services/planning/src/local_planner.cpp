#include "comap/planning/local_planner.hpp"

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "comap/planning/fmm.hpp"

namespace comap::planning {

Action control_action(const Pose2& robot, Point2 waypoint, double threshold_deg) {
  const Point2 d = waypoint - robot.translation();
  if (d.norm() < 1e-9) return Action::kStop;
  const double angle = angle_diff(std::atan2(d.y, d.x), robot.theta);
  const double threshold = deg_to_rad(threshold_deg);
  if (std::abs(angle) < threshold) return Action::kMoveForward;
  return angle > 0 ? Action::kTurnLeft : Action::kTurnRight;
}

LocalPlannerOptions LocalPlannerOptions::from(const Config& c) {
  LocalPlannerOptions o;
  o.robot_radius_m = c.robot.radius_m;
  o.obstacle_resistance = c.planning.obstacle_resistance;
  o.epsilon = c.planning.fmm_epsilon;
  o.tau = c.planning.fmm_tau;
  o.lambda_o = c.planning.fmm_lambda_o;
  return o;
}

namespace {

std::string xy(Point2 p) {
  std::string s = "(";
  s.append(format_number(std::round(p.x * 100) / 100)).append(", ").append(format_number(std::round(p.y * 100) / 100));
  return s.append(")");
}

/// The part of the map a local plan needs: the box around robot and goal,
/// with the robot's own body cleared and the other robots' bodies added.
struct Crop {
  OccupancyMap map;
  int x0{0}, y0{0};  // offset of the crop in the full map

  Crop(const OccupancyMap& full, Point2 robot, Point2 goal, const std::vector<Point2>& others, double margin,
       double radius) {
    const auto& g = full.geometry();
    const Cell lo = g.world_to_cell({std::min(robot.x, goal.x) - margin, std::min(robot.y, goal.y) - margin});
    const Cell hi = g.world_to_cell({std::max(robot.x, goal.x) + margin, std::max(robot.y, goal.y) + margin});
    x0 = std::clamp(lo.x, 0, g.width - 1), y0 = std::clamp(lo.y, 0, g.height - 1);
    const int x1 = std::clamp(hi.x, 0, g.width - 1), y1 = std::clamp(hi.y, 0, g.height - 1);
    const int w = x1 - x0 + 1;
    map = OccupancyMap(GridGeometry{w, y1 - y0 + 1, g.resolution,
                                    {g.origin.x + x0 * g.resolution, g.origin.y + y0 * g.resolution}});
    for (int y = y0; y <= y1; ++y) {
      const std::size_t from = static_cast<std::size_t>(y) * g.width + x0, to = static_cast<std::size_t>(y - y0) * w;
      std::copy_n(full.explored().data().begin() + from, w, map.explored().data().begin() + to);
      std::copy_n(full.occupied().data().begin() + from, w, map.occupied().data().begin() + to);
    }
    const auto& cg = map.geometry();
    // The fused map marks this robot's own body occupied: that is floor it stands on.
    for_each_cell_in_disc(cg, robot, radius + g.resolution, [&](Cell c) { map.set(c, CellState::kFree); });
    for (const Point2& o : others)
      for_each_cell_in_disc(cg, o, radius, [&](Cell c) { map.set(c, CellState::kOccupied); });
  }
};

Result<void> check_request(const LocalPlanRequest& r) {
  if (!r.map) return make_error(ErrorCode::kInvalidArgument, "local plan: no map");
  const auto& g = r.map->geometry();
  if (!r.robot.is_finite() || !g.contains(g.world_to_cell(r.robot.translation())))
    return make_error(ErrorCode::kOutOfRange, "local plan: robot at " + xy(r.robot.translation()) + " is outside the map");
  if (!std::isfinite(r.goal.x) || !std::isfinite(r.goal.y) || !g.contains(g.world_to_cell(r.goal)))
    return make_error(ErrorCode::kOutOfRange, "local plan: goal " + xy(r.goal) + " is outside the map");
  return {};
}

/// A goal's field over one crop, kept for the next steps. The march stops
/// once the cells a step reads (the robot's cell and its lookahead window)
/// are frozen; its support is every cell the march read: the frozen cells
/// and their axis neighbours out to two (the second-order stencil). A later
/// step with the same sources and the same passable cells over that support
/// (whatever the crop) would march the same way, freeze the same cells with
/// the same values in the same order; if those include every open cell it
/// reads (or the march ran to its end, so that the rest is unreachable), the
/// kept field answers it bit for bit.
struct KeptField {
  bool valid{false};
  int x0{0}, y0{0};                 // the crop's offset in the full map
  GridMap<std::uint8_t> passable;   // over the crop
  GridMap<float> values;            // over the crop; kUnreachable where not frozen
  std::vector<Cell> sources;        // full-map cells
  bool complete{false};             // the march ran to its end
  int sx0{0}, sy0{0}, sw{0}, sh{0};  // the support's box in crop cells (may reach 2 cells past the crop)
  std::vector<std::uint8_t> support;

  float at_full(int x, int y) const {
    const Cell c{x - x0, y - y0};
    return values.contains(c) ? values[c] : kUnreachable;
  }

  void find_support() {
    const int w = values.width(), h = values.height();
    int bx0 = w, bx1 = -1, by0 = h, by1 = -1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (std::isfinite(values(x, y))) bx0 = std::min(bx0, x), bx1 = std::max(bx1, x), by0 = std::min(by0, y), by1 = std::max(by1, y);
    if (bx1 < 0) {
      sw = sh = 0;
      support.clear();
      return;
    }
    sx0 = bx0 - 2, sy0 = by0 - 2, sw = bx1 - bx0 + 5, sh = by1 - by0 + 5;
    support.assign(static_cast<std::size_t>(sw) * sh, 0);
    for (int y = by0; y <= by1; ++y)
      for (int x = bx0; x <= bx1; ++x) {
        if (!std::isfinite(values(x, y))) continue;
        std::uint8_t* s = support.data() + static_cast<std::size_t>(y - sy0) * sw + (x - sx0);
        for (int k = -2; k <= 2; ++k) s[k] = 1, s[static_cast<std::ptrdiff_t>(k) * sw] = 1;
      }
  }
};

class FmmLocalPlanner final : public LocalPlanner {
 public:
  explicit FmmLocalPlanner(const LocalPlannerOptions& o) : o_(o) {}
  std::string name() const override { return "fmm"; }
  LocalPlannerStats stats() const override { return stats_; }

  Result<LocalPlan> plan(const LocalPlanRequest& r) override {
    if (auto ok = check_request(r); !ok) return ok.error();
    if ((r.goal - r.robot.translation()).norm() <= o_.goal_radius_m) return LocalPlan{r.goal, true};
    // First in the box around robot and goal; if the path leaves it, on the whole map.
    auto plan = plan_in(Crop(*r.map, r.robot.translation(), r.goal, r.other_robots, o_.crop_margin_m, o_.robot_radius_m), r);
    if (plan) return *plan;
    const double whole = r.map->geometry().width_m() + r.map->geometry().height_m();
    auto full = plan_in(Crop(*r.map, r.robot.translation(), r.goal, r.other_robots, whole, o_.robot_radius_m), r);
    if (full) return *full;
    return make_error(ErrorCode::kUnreachable,
                      "local plan: no path from " + xy(r.robot.translation()) + " to " + xy(r.goal));
  }

 private:
  /// Whether kept_ answers a step on this crop (see KeptField).
  bool kept_answers(const Crop& crop, const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources,
                    const std::vector<Cell>& reads) const {
    const KeptField& k = kept_;
    if (!k.valid || k.values.geometry().resolution != passable.geometry().resolution) return false;
    if (sources.size() != k.sources.size()) return false;
    for (std::size_t i = 0; i < sources.size(); ++i)
      if (!(Cell{sources[i].x + crop.x0, sources[i].y + crop.y0} == k.sources[i])) return false;
    for (const Cell& c : reads)
      if (passable.contains(c) && passable[c] && !k.complete && !std::isfinite(k.at_full(c.x + crop.x0, c.y + crop.y0)))
        return false;
    const int dx = k.x0 - crop.x0, dy = k.y0 - crop.y0;  // kept crop cell + (dx, dy) = this crop's cell
    for (int y = 0; y < k.sh; ++y) {
      const std::uint8_t* s = k.support.data() + static_cast<std::size_t>(y) * k.sw;
      const int ky = y + k.sy0;
      for (int x = 0; x < k.sw; ++x) {
        if (!s[x]) continue;
        const int kx = x + k.sx0;
        const bool was = k.passable.contains({kx, ky}) && k.passable(kx, ky);
        const Cell here{kx + dx, ky + dy};
        const bool is = passable.contains(here) && passable[here];
        if (was != is) return false;
      }
    }
    return true;
  }

  /// The goal's field at the cells `reads` (this crop's cells): the kept one
  /// when it answers, else a march that stops once they are frozen.
  void field_for(const Crop& crop, const GridMap<std::uint8_t>& passable, const std::vector<Cell>& sources,
                 const std::vector<Cell>& reads) {
    ++stats_.fields;
    if (o_.reuse_fields && kept_answers(crop, passable, sources, reads)) {
      ++stats_.fields_reused;
      return;
    }
    KeptField& k = kept_;
    if (o_.reuse_fields) {
      k.complete = fm_.solve_until(passable, sources, reads, k.values);
    } else {
      fm_.solve(passable, sources, k.values);
      k.complete = true;
    }
    k.valid = true;
    k.x0 = crop.x0, k.y0 = crop.y0;
    k.passable = passable;
    k.sources.clear();
    for (const Cell& c : sources) k.sources.push_back({c.x + crop.x0, c.y + crop.y0});
    if (o_.reuse_fields) k.find_support();
  }

  std::optional<LocalPlan> plan_in(const Crop& crop, const LocalPlanRequest& r) {
    const auto& g = crop.map.geometry();
    const GridMap<std::uint8_t> passable = passable_cells(crop.map, {o_.robot_radius_m, true});
    // The goal and the cells within two of it (the authors' goal radius).
    const Cell gc = g.world_to_cell(r.goal);
    std::vector<Cell> sources{gc};
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const Cell c{gc.x + dx, gc.y + dy};
        if (dx * dx + dy * dy <= 4 && g.contains(c) && passable[c]) sources.push_back(c);
      }
    // The waypoint: within the lookahead, the lowest value of the field with
    // eq. 7 applied. Eq. 7 only matters where a waypoint is chosen, so D_o
    // (capped at tau cells) is taken there only.
    const Cell rc = g.world_to_cell(r.robot.translation());
    const int reach = static_cast<int>(std::ceil(o_.lookahead_m / g.resolution));
    // The field is read at the robot's cell and in the window only.
    std::vector<Cell> reads{rc};
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx)
        if (dx * dx + dy * dy <= reach * reach && g.contains({rc.x + dx, rc.y + dy})) reads.push_back({rc.x + dx, rc.y + dy});
    field_for(crop, passable, sources, reads);
    const int fx = crop.x0, fy = crop.y0;
    auto field = [&](Cell c) { return kept_.at_full(c.x + fx, c.y + fy); };
    auto resisted = [&](Cell c) {
      if (!o_.obstacle_resistance) return field(c);
      const double d_o = obstacle_distance_at(crop.map, c, o_.tau);
      return static_cast<float>(obstacle_resistance(field(c), d_o, o_.epsilon, o_.tau, o_.lambda_o));
    };
    // Candidates: passable cells of the window at least two cells out, on
    // which the plain field has dropped by at least half their distance from
    // the robot (real progress toward the goal). Eq. 7 then picks among them;
    // without that, its division can make a cell next to the robot the
    // lowest, and the robot turns on the spot.
    const float here = field(rc);
    for (const bool with_resistance : {true, false}) {
      std::optional<Cell> best;
      float best_v = std::numeric_limits<float>::infinity();
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dx = -reach; dx <= reach; ++dx) {
          const Cell c{rc.x + dx, rc.y + dy};
          const int d2 = dx * dx + dy * dy;
          if (!g.contains(c) || d2 > reach * reach || !passable[c] || !std::isfinite(field(c))) continue;
          if (with_resistance && (d2 < 4 || !(field(c) <= here - 0.5f * std::sqrt(static_cast<float>(d2)) * g.resolution)))
            continue;
          const float v = with_resistance ? resisted(c) : field(c);
          if (v < best_v) best_v = v, best = c;
        }
      if (best && (with_resistance || field(*best) < here || !std::isfinite(here))) return LocalPlan{g.cell_center(*best), false};
    }
    return std::nullopt;
  }

  LocalPlannerOptions o_;
  FastMarching fm_;
  KeptField kept_;
  LocalPlannerStats stats_;
};

class OmplLocalPlanner final : public LocalPlanner {
 public:
  explicit OmplLocalPlanner(const LocalPlannerOptions& o) : o_(o) { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); }
  std::string name() const override { return "ompl"; }

  Result<LocalPlan> plan(const LocalPlanRequest& r) override {
    if (auto ok = check_request(r); !ok) return ok.error();
    if ((r.goal - r.robot.translation()).norm() <= o_.goal_radius_m) return LocalPlan{r.goal, true};
    const Crop crop(*r.map, r.robot.translation(), r.goal, r.other_robots, o_.crop_margin_m, o_.robot_radius_m);
    const auto& g = crop.map.geometry();
    const GridMap<std::uint8_t> passable = passable_cells(crop.map, {o_.robot_radius_m, true});
    auto open = [&](double x, double y) {
      const Cell c = g.world_to_cell({x, y});
      return g.contains(c) && passable[c] != 0;
    };
    // A goal on an inflated cell (a frontier by a wall) moves to the nearest open cell nearby.
    Point2 goal = r.goal;
    if (!open(goal.x, goal.y)) {
      double best = 1e9;
      const Cell gc = g.world_to_cell(goal);
      for (int dy = -5; dy <= 5; ++dy)
        for (int dx = -5; dx <= 5; ++dx) {
          const Cell c{gc.x + dx, gc.y + dy};
          if (g.contains(c) && passable[c] && std::hypot(dx, dy) < best) best = std::hypot(dx, dy), goal = g.cell_center(c);
        }
      if (best > 1e8) return make_error(ErrorCode::kUnreachable, "local plan (ompl): no open cell near the goal " + xy(r.goal));
    }

    auto space = std::make_shared<ompl::base::RealVectorStateSpace>(2);
    ompl::base::RealVectorBounds bounds(2);
    bounds.setLow(0, g.origin.x), bounds.setHigh(0, g.origin.x + g.width_m());
    bounds.setLow(1, g.origin.y), bounds.setHigh(1, g.origin.y + g.height_m());
    space->setBounds(bounds);
    ompl::geometric::SimpleSetup ss(space);
    // The robot's own cell counts as open: it may stand on an inflated cell.
    const Cell start_cell = g.world_to_cell(r.robot.translation());
    ss.setStateValidityChecker([&](const ompl::base::State* s) {
      const auto* v = s->as<ompl::base::RealVectorStateSpace::StateType>();
      return open(v->values[0], v->values[1]) || g.world_to_cell({v->values[0], v->values[1]}) == start_cell;
    });
    space->setLongestValidSegmentFraction(0.5 * g.resolution / std::max(g.width_m(), g.height_m()));
    ompl::base::ScopedState<> start(space), target(space);
    start[0] = r.robot.x, start[1] = r.robot.y;
    target[0] = goal.x, target[1] = goal.y;
    ss.setStartAndGoalStates(start, target, 0.5 * o_.goal_radius_m);
    ss.setPlanner(std::make_shared<ompl::geometric::RRTConnect>(ss.getSpaceInformation()));
    if (!ss.solve(o_.ompl_time_limit_s) || !ss.haveExactSolutionPath())
      return make_error(ErrorCode::kUnreachable, "local plan (ompl): no path from " + xy(r.robot.translation()) +
                                                     " to " + xy(r.goal) + " within the time limit");
    ss.simplifySolution(o_.ompl_time_limit_s);
    const auto& path = ss.getSolutionPath();
    // The first point of the path at the lookahead distance from the robot.
    Point2 prev = r.robot.translation();
    for (std::size_t i = 1; i < path.getStateCount(); ++i) {
      const auto* v = path.getState(i)->as<ompl::base::RealVectorStateSpace::StateType>();
      const Point2 p{v->values[0], v->values[1]};
      const double from = (prev - r.robot.translation()).norm(), to = (p - r.robot.translation()).norm();
      if (to >= o_.lookahead_m) {
        const double t = to > from ? std::clamp((o_.lookahead_m - from) / (to - from), 0.0, 1.0) : 1.0;
        return LocalPlan{prev + t * (p - prev), false};
      }
      prev = p;
    }
    return LocalPlan{prev, false};
  }

 private:
  LocalPlannerOptions o_;
};

}  // namespace

std::vector<std::string> local_planner_names() { return {"fmm", "ompl"}; }

std::unique_ptr<LocalPlanner> make_local_planner(const std::string& name, const LocalPlannerOptions& options) {
  if (name == "fmm") return std::make_unique<FmmLocalPlanner>(options);
  if (name == "ompl") return std::make_unique<OmplLocalPlanner>(options);
  throw Exception(ErrorCode::kNotFound, "unknown local planner '" + name + "' (valid: fmm, ompl)");
}

Navigator::Navigator(std::unique_ptr<LocalPlanner> planner, double controller_threshold_deg, int stuck_after)
    : planner_(std::move(planner)), threshold_deg_(controller_threshold_deg), stuck_after_(stuck_after) {}

Action Navigator::next_action(const OccupancyMap& map, const Pose2& pose, bool bumped,
                              const std::optional<Point2>& goal, const std::vector<Point2>& other_robots) {
  bumps_in_a_row_ = bumped ? bumps_in_a_row_ + 1 : 0;
  error_.reset();
  at_goal_ = false;
  if (!recovery_.empty()) {
    // A bump while backing out ends the manoeuvre: plan afresh from here.
    if (!(bumped && recovery_.front() == Action::kMoveForward)) {
      const Action a = recovery_.front();
      recovery_.erase(recovery_.begin());
      return a;
    }
    recovery_.clear();
  }
  if (bumps_in_a_row_ >= stuck_after_) {
    // Turn away from the side the waypoint was on (that is where it kept
    // pushing), about 90 degrees in 12.5 degree turns, then drive on.
    bool left = true;
    if (waypoint_) {
      const Point2 d = *waypoint_ - pose.translation();
      left = angle_diff(std::atan2(d.y, d.x), pose.theta) < 0;
    }
    recovery_.assign(7, left ? Action::kTurnLeft : Action::kTurnRight);
    recovery_.insert(recovery_.end(), 3, Action::kMoveForward);
    bumps_in_a_row_ = 0;
    const Action a = recovery_.front();
    recovery_.erase(recovery_.begin());
    return a;
  }
  if (!goal) return Action::kStop;
  auto plan = planner_->plan({&map, pose, *goal, other_robots});
  if (!plan) {
    error_ = plan.error();
    return Action::kStop;
  }
  if (plan->reached) {
    at_goal_ = true;
    return Action::kTurnLeft;
  }
  waypoint_ = plan->waypoint;
  return control_action(pose, plan->waypoint, threshold_deg_);
}

}  // namespace comap::planning
