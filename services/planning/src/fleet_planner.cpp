#include "comap/planning/fleet_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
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
    : options_(options),
      planner_(options.planner ? options.planner : make_global_planner(options.global_planner, options.config)) {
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
    if (!r || !r->goal || options_.config.planning.give_up_after_steps == 0) continue;
    const double d = (s.pose.translation() - *r->goal).norm();
    if (d < r->closest - 0.1) {
      r->closest = d;
      r->stalled = 0;
    } else if (++r->stalled >= options_.config.planning.give_up_after_steps) {
      given_up_.push_back(*r->goal);
      ++stats_.goals_given_up;
      r->goal.reset();
      plan_due_ = true;
    }
  }
}

bool FleetPlanner::plan_due() const {
  const auto& p = options_.config.planning;
  const bool idle = p.replan_when_idle && std::any_of(robots_.begin(), robots_.end(), [](const auto& r) { return r->arrived; });
  return !robots_.empty() && (plan_due_ || last_plan_step_ < 0 || step_ - last_plan_step_ >= p.global_period_steps || idle);
}

Result<StepStart> FleetPlanner::begin_step(const OccupancyMap& map, const std::vector<RobotStatus>& robots) {
  if (phase_ != Phase::kIdle)
    return make_error(ErrorCode::kFailedPrecondition, "fleet planner: begin_step called twice without act()");
  std::set<RobotId> ids;
  for (const RobotStatus& s : robots)
    if (!ids.insert(s.id).second) return make_error(ErrorCode::kInvalidArgument, "fleet planner: robot '" + s.id.str() + "' listed twice");

  if (step_ > 0) give_up_stalled_goals(robots);  // for where the last step took them
  sync_fleet(robots);
  phase_ = Phase::kPlanned;
  StepStart start;
  if (!plan_due()) return start;

  plan_started_ = Clock::now();
  std::vector<RobotInput> inputs;
  for (const RobotStatus& s : robots) inputs.push_back({s.id, s.pose});
  PrepareOptions prep{options_.config.robot.radius_m, options_.config.mapping, given_up_};
  prep.field_horizon_m = planner_->field_horizon_m();
  PlanningInput in = prepare_planning_input(map, inputs, prep);
  for (std::size_t i = 0; i < robots_.size(); ++i) in.past_positions[i] = robots_[i]->past_positions;
  for (const auto& r : departed_) in.departed_positions.insert(in.departed_positions.end(), r->past_positions.begin(), r->past_positions.end());
  in.past_goals = past_goals_;
  in.cycle = cycle_;
  in.seed = options_.config.seed;
  if (!in.any_frontier_reachable()) {
    stats_.global_planning_s += seconds_since(plan_started_);
    phase_ = Phase::kIdle;
    start.done = true;
    return start;
  }
  plan_positions_.clear();
  for (const RobotStatus& s : robots) plan_positions_.push_back(s.pose.translation());
  phase_ = Phase::kPlanDue;
  start.input = std::move(in);
  return start;
}

Result<void> FleetPlanner::assign(const Assignment& a) {
  if (phase_ != Phase::kPlanDue)
    return make_error(ErrorCode::kFailedPrecondition, "fleet planner: an assignment came with no plan due");
  if (a.goals.size() != robots_.size())
    return make_error(ErrorCode::kInvalidArgument, "fleet planner: an assignment of " + std::to_string(a.goals.size()) +
                                                       " goals for " + std::to_string(robots_.size()) + " robots");
  for (const auto& g : a.goals)
    if (g && !std::isfinite(g->x + g->y)) return make_error(ErrorCode::kInvalidArgument, "fleet planner: a goal is not finite");
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = *robots_[i];
    r.past_positions.push_back(plan_positions_[i]);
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
  const double s = seconds_since(plan_started_);
  stats_.global_planning_s += s;
  stats_.plan_s += s;
  ++stats_.plans;
  ++cycle_;
  last_plan_step_ = step_;
  plan_due_ = false;
  phase_ = Phase::kPlanned;
  return {};
}

Result<std::vector<Action>> FleetPlanner::act(const OccupancyMap& map, const std::vector<RobotStatus>& robots) {
  if (phase_ == Phase::kPlanDue) return make_error(ErrorCode::kFailedPrecondition, "fleet planner: a plan is due before act()");
  if (phase_ == Phase::kIdle) return make_error(ErrorCode::kFailedPrecondition, "fleet planner: act() without begin_step()");
  if (robots.size() != robots_.size())
    return make_error(ErrorCode::kInvalidArgument, "fleet planner: act() for another fleet than begin_step()'s");
  const auto t0 = Clock::now();
  std::vector<Action> actions;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = *robots_[i];
    actions.push_back(r.navigator.next_action(map, robots[i].pose, robots[i].bumped, r.goal, {}));
    // Arriving at its goal (not being there) asks for an early plan, once.
    const bool was_there = r.at_goal;
    r.at_goal = r.navigator.at_goal();
    r.arrived = r.at_goal && !was_there;
  }
  stats_.local_planning_s += seconds_since(t0);
  ++step_;
  phase_ = Phase::kIdle;
  return actions;
}

Result<FleetDecision> FleetPlanner::decide(const OccupancyMap& map, const std::vector<RobotStatus>& robots) {
  auto start = begin_step(map, robots);
  if (!start) return start.error();
  FleetDecision decision;
  if (start->done) {
    decision.done = true;
    decision.reason = "no_reachable_frontier";
    return decision;
  }
  if (start->input) {
    decision.planned = true;
    if (auto ok = assign(planner_->plan(*start->input)); !ok) return ok.error();
  }
  auto actions = act(map, robots);
  if (!actions) return actions.error();
  decision.actions = std::move(*actions);
  return decision;
}

}  // namespace comap::planning
