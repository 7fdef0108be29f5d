#include "comap/planning/fleet_planner.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <set>

namespace comap::planning {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

struct FleetPlanner::Robot {
  Robot(RobotId robot, Navigator nav) : id(std::move(robot)), navigator(std::move(nav)) {}

  RobotId id;
  Navigator navigator;
  std::optional<Point2> goal;
  std::vector<Point2> goals_given;
  std::vector<Point2> past_positions;  // at each earlier planning cycle
  bool arrived{false};                 // reached its goal at the last step (it was not there the step before)
  bool at_goal{false};
  double closest{0};                   // the nearest it has been to its goal
  int stalled{0};                      // steps since it last got closer
};

FleetPlanner::FleetPlanner(const FleetPlannerOptions& options)
    : options_(options), planner_(make_global_planner(options.global_planner, options.config.seed)) {
  (void)make_local_planner(options_.local_planner, {});  // an unknown name fails here, before any robot
}

FleetPlanner::~FleetPlanner() = default;

FleetPlanner::Robot* FleetPlanner::find(const RobotId& id) {
  for (auto& r : robots_)
    if (r->id == id) return r.get();
  return nullptr;
}

const FleetPlanner::Robot* FleetPlanner::find(const RobotId& id) const {
  for (const auto& r : robots_)
    if (r->id == id) return r.get();
  return nullptr;
}

std::optional<Point2> FleetPlanner::goal_of(const RobotId& id) const {
  const Robot* r = find(id);
  return r ? r->goal : std::nullopt;
}

std::vector<Point2> FleetPlanner::goals_given(const RobotId& id) const {
  if (const Robot* r = find(id)) return r->goals_given;
  for (const auto& r : departed_)
    if (r->id == id) return r->goals_given;
  return {};
}

void FleetPlanner::sync_fleet(const std::vector<RobotStatus>& robots) {
  std::vector<std::unique_ptr<Robot>> next;
  for (const RobotStatus& s : robots) {
    auto it = std::find_if(robots_.begin(), robots_.end(), [&](const auto& r) { return r && r->id == s.id; });
    if (it != robots_.end()) {
      next.push_back(std::move(*it));
      continue;
    }
    const auto& c = options_.config;
    next.push_back(std::make_unique<Robot>(
        s.id, Navigator(make_local_planner(options_.local_planner, LocalPlannerOptions::from(c)),
                        c.planning.controller_threshold_deg)));
    plan_due_ = true;  // a robot that joins gets a goal at once
  }
  for (auto& r : robots_) {
    if (!r) continue;
    departed_.push_back(std::move(r));  // its goal is free for the others at the next plan
    plan_due_ = true;
  }
  robots_ = std::move(next);
}

void FleetPlanner::give_up_stalled_goals(const std::vector<RobotStatus>& robots) {
  for (const RobotStatus& s : robots) {
    Robot* r = find(s.id);
    if (!r || !r->goal) continue;
    const double d = (s.pose.translation() - *r->goal).norm();
    if (d < r->closest - 0.1) {
      r->closest = d;
      r->stalled = 0;
    } else if (++r->stalled >= options_.give_up_after_steps) {
      given_up_.push_back(*r->goal);
      ++stats_.goals_given_up;
      r->goal.reset();
      plan_due_ = true;
    }
  }
}

bool FleetPlanner::global_plan(const OccupancyMap& map, const std::vector<RobotStatus>& robots) {
  const auto t0 = Clock::now();
  std::vector<RobotInput> inputs;
  for (const RobotStatus& s : robots) inputs.push_back({s.id, s.pose});
  PrepareOptions prep{options_.config.robot.radius_m, options_.config.mapping, given_up_};
  PlanningInput in = prepare_planning_input(map, inputs, prep);
  for (std::size_t i = 0; i < robots_.size(); ++i) in.past_positions[i] = robots_[i]->past_positions;
  in.past_goals = past_goals_;
  in.cycle = cycle_;
  if (!in.any_frontier_reachable()) {
    stats_.global_planning_s += seconds_since(t0);
    return false;
  }
  const Assignment a = planner_->plan(in);
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = *robots_[i];
    r.past_positions.push_back(inputs[i].pose.translation());
    // The progress count survives a plan that gives the same goal again.
    const bool same = r.goal && a.goals[i] && (*r.goal - *a.goals[i]).norm() < 0.5;
    r.goal = a.goals[i];
    r.arrived = false;
    if (!same) {
      r.closest = std::numeric_limits<double>::infinity();
      r.stalled = 0;
    }
    if (r.goal) {
      r.goals_given.push_back(*r.goal);
      past_goals_.push_back(*r.goal);
    }
  }
  const double s = seconds_since(t0);
  stats_.global_planning_s += s;
  stats_.plan_s += s;
  ++stats_.plans;
  ++cycle_;
  last_plan_step_ = step_;
  plan_due_ = false;
  return true;
}

Result<FleetDecision> FleetPlanner::decide(const OccupancyMap& map, const std::vector<RobotStatus>& robots) {
  std::set<RobotId> ids;
  for (const RobotStatus& s : robots)
    if (!ids.insert(s.id).second) return make_error(ErrorCode::kInvalidArgument, "fleet planner: robot '" + s.id.str() + "' listed twice");

  FleetDecision decision;
  if (step_ > 0) give_up_stalled_goals(robots);  // for where the last step took them
  sync_fleet(robots);

  const int period = options_.config.planning.global_period_steps;
  const bool idle =
      options_.replan_when_idle && std::any_of(robots_.begin(), robots_.end(), [](const auto& r) { return r->arrived; });
  if (!robots_.empty() && (plan_due_ || last_plan_step_ < 0 || step_ - last_plan_step_ >= period || idle)) {
    decision.planned = true;
    if (!global_plan(map, robots)) {
      decision.done = true;
      decision.reason = "no_reachable_frontier";
      return decision;
    }
  }

  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = *robots_[i];
    decision.actions.push_back(r.navigator.next_action(map, robots[i].pose, robots[i].bumped, r.goal, {}));
    // Arriving at its goal (not being there) asks for an early plan, once.
    const bool was_there = r.at_goal;
    r.at_goal = r.navigator.at_goal();
    r.arrived = r.at_goal && !was_there;
  }
  stats_.local_planning_s += seconds_since(t0);
  ++step_;
  return decision;
}

}  // namespace comap::planning
