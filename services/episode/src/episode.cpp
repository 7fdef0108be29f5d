#include "comap/episode/episode.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "comap/planning/observation.hpp"
#include "comap/referee/coverage.hpp"

namespace comap::episode {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

mapping::Intrinsics intrinsics_of(const sim::CameraModel& c) { return {c.width, c.height, c.fx, c.fy, c.cx, c.cy}; }

}  // namespace

std::vector<const planning::PlanningInput*> Decision::inputs() const {
  std::vector<const planning::PlanningInput*> all;
  if (input) all.push_back(&*input);
  for (const auto& in : robot_inputs) all.push_back(&in);
  return all;
}

planning::Assignment joined(const std::vector<planning::Assignment>& plans) {
  if (plans.size() == 1) return plans.front();
  planning::Assignment all;
  for (const auto& p : plans) {
    all.goals.insert(all.goals.end(), p.goals.begin(), p.goals.end());
    all.nodes.insert(all.nodes.end(), p.nodes.begin(), p.nodes.end());
    all.reasons.insert(all.reasons.end(), p.reasons.begin(), p.reasons.end());
  }
  return all;
}

Episode::Episode(Scene scene, const EpisodeOptions& options)
    : options_(options),
      policy_(options.planner ? options.planner : planning::make_global_planner(options.global_planner, options.config)),
      sim_(std::make_unique<sim::FleetSim>(std::move(scene), options.config)),
      decentralised_(policy_->decentralised()) {
  start();
}

Episode::~Episode() = default;

void Episode::reset(std::uint64_t seed) {
  options_.config.seed = seed;
  sim_->reset(seed);
  start();
}

void Episode::reset(Scene scene, std::uint64_t seed) {
  options_.config.seed = seed;
  sim_.reset();  // the old scene's physics and renderer go before the new ones are built
  sim_ = std::make_unique<sim::FleetSim>(std::move(scene), options_.config);
  start();
}

void Episode::start() {
  const Config& c = options_.config;
  mapper_.emplace(sim_->scene().map_geometry(c.map.size_cells), c.mapping, c.robot);
  planner_.reset();
  if (!decentralised_)
    planner_ = std::make_unique<planning::FleetPlanner>(
        planning::FleetPlannerOptions{c, options_.global_planner, options_.local_planner, policy_});
  own_.clear();
  departed_planners_.clear();
  due_.clear();
  fleet_.clear();
  robots_.clear();
  departed_.clear();
  coverage_curve_.clear();
  trajectory_ = GridMap<std::uint8_t>(mapper_->map().geometry(), 0);
  behaviour_.emplace(mapper_->map().geometry(), 0.5, planning::LocalPlannerOptions{}.goal_radius_m);
  step_ = 0;
  max_steps_ = referee::horizon_steps(c.episode, sim_->scene().explorable_area_m2, options_.max_steps);
  done_ = false;
  terminated_by_.clear();
  phase_ = Phase::kIdle;
  decision_ = Decision{};
  decision_pending_ = false;
  closed_ = false;
  reward_ = 0;
  decisions_ = -1;  // the first decision opens the first period
  time_ = TimeSplit{};

  for (int i = 0; i < c.episode.robots; ++i) add_robot().value();
  observe_and_map();
  // Counted once here, then kept up to date from the cells each step explores.
  mapper_->keep_newly_explored();
  coverage_.emplace(mapper_->map(), sim_->scene());
  const auto& cov = coverage_->coverage();
  coverage_curve_.push_back(cov.percent);
  explored_m2_ = cov.covered_m2;
  period_start_step_ = 0;
  period_start_m2_ = explored_m2_;
}

Result<RobotId> Episode::add_robot(const sim::SpawnRequest& request) {
  auto id = sim_->add_robot(request);
  if (!id) return id.error();
  const Pose2 pose = sim_->robot(*id)->pose;
  if (auto ok = mapper_->add_robot(*id, pose); !ok) {
    (void)sim_->remove_robot(*id);
    return ok.error();
  }
  if (decentralised_) {
    const Config& c = options_.config;
    OwnMap own{mapping::Mapper(mapper_->map().geometry(), c.mapping, c.robot),
               std::make_unique<planning::FleetPlanner>(
                   planning::FleetPlannerOptions{c, options_.global_planner, options_.local_planner, policy_})};
    (void)own.mapper.add_robot(*id, pose);  // the fused mapper took this id and pose
    own_.emplace(*id, std::move(own));
  }
  robots_.push_back({*id, step_, -1, {pose}, {}, 0});
  planning::mark_trajectory(trajectory_, pose.translation(), pose.translation());
  return *id;
}

Result<void> Episode::remove_robot(const RobotId& id) {
  auto it = std::find_if(robots_.begin(), robots_.end(), [&](const RobotRecord& r) { return r.id == id; });
  if (it == robots_.end()) return make_error(ErrorCode::kNotFound, "episode: no robot '" + id.str() + "'");
  (void)sim_->remove_robot(id);
  (void)mapper_->remove_robot(id);
  if (auto own = own_.find(id); own != own_.end()) {
    departed_planners_.emplace_back(id, std::move(own->second.planner));
    own_.erase(own);
  }
  it->left_step = step_;
  departed_.push_back(std::move(*it));
  robots_.erase(it);  // the planner frees its goal at the next step
  return {};
}

std::optional<Point2> Episode::goal_of(const RobotId& id) const {
  const bool here = std::any_of(robots_.begin(), robots_.end(), [&](const RobotRecord& r) { return r.id == id; });
  const planning::FleetPlanner* planner = planner_of(id);
  return here && planner ? planner->goal_of(id) : std::nullopt;
}

const OccupancyMap* Episode::own_map(const RobotId& id) const {
  const auto own = own_.find(id);
  return own == own_.end() ? nullptr : &own->second.mapper.map();
}

const planning::FleetPlanner* Episode::planner_of(const RobotId& id) const {
  if (planner_) return planner_.get();
  if (auto own = own_.find(id); own != own_.end()) return own->second.planner.get();
  for (const auto& [left, planner] : departed_planners_)
    if (left == id) return planner.get();
  return nullptr;
}

planning::FleetPlannerStats Episode::planner_stats() const {
  if (planner_) return planner_->stats();
  planning::FleetPlannerStats sum;
  const auto add = [&](const planning::FleetPlanner& p) {
    const auto& s = p.stats();
    sum.plans += s.plans;
    sum.global_planning_s += s.global_planning_s;
    sum.plan_s += s.plan_s;
    sum.local_planning_s += s.local_planning_s;
    sum.goals_given_up += s.goals_given_up;
  };
  for (const auto& [id, own] : own_) add(*own.planner);
  for (const auto& [id, planner] : departed_planners_) add(*planner);
  return sum;
}

double Episode::coverage_pct() const { return referee::coverage(mapper_->map(), sim_->scene()).percent; }

TimeSplit Episode::time_split() const {
  TimeSplit t = time_;
  const auto stats = planner_stats();
  t.global_planning = stats.global_planning_s;
  t.local_planning = stats.local_planning_s;
  return t;
}

void Episode::observe_and_map() {
  auto t0 = Clock::now();
  auto obs = sim_->observe();
  time_.sim += seconds_since(t0);
  t0 = Clock::now();
  std::vector<mapping::DepthFrame> frames;
  const auto k = intrinsics_of(sim_->camera());
  for (auto& o : obs) frames.push_back({o.id, o.step, o.pose, o.camera.height_m, k, std::move(o.depth)});
  for (const auto& f : frames) {
    auto own = own_.find(f.robot);
    if (own == own_.end()) continue;
    std::vector<Point2> others;  // the robots in its view are told from walls; it knows no more of them
    for (const auto& o : frames)
      if (o.robot != f.robot) others.push_back(o.pose.translation());
    (void)own->second.mapper.integrate(f, others);  // a refused frame is counted and logged there
  }
  mapper_->integrate_all(frames);
  time_.mapping += seconds_since(t0);
}

void Episode::close_period() {
  decision_ = Decision{};
  if (decisions_ >= 0) {
    const auto& e = options_.config.episode;
    decision_.steps = step_ - period_start_step_;
    decision_.explored_m2_gained = explored_m2_ - period_start_m2_;
    decision_.reward =
        e.area_reward_per_m2 * decision_.explored_m2_gained + e.step_reward * decision_.steps + e.cycle_reward;
    reward_ += decision_.reward;
  }
  ++decisions_;
  period_start_step_ = step_;
  period_start_m2_ = explored_m2_;
}

void Episode::end(const referee::Outcome& outcome) {
  done_ = true;
  terminated_by_ = outcome.reason;
  if (decisions_ >= 0) close_period();
  else decision_ = Decision{};  // ended before its first plan: no period to reward
  decision_.terminated = outcome.terminated();
  decision_.truncated = outcome.truncated();
}

void Episode::begin_step() {
  fleet_.clear();
  for (const RobotRecord& r : robots_) {
    const auto state = sim_->robot(r.id);
    fleet_.push_back({r.id, state->pose, state->bumped});
  }
  if (decentralised_) {
    begin_own_steps();
    return;
  }
  auto start = planner_->begin_step(mapper_->map(), fleet_).value();
  const referee::PlannerReport planner{start.done, referee::kNoReachableFrontierReason};
  if (const auto outcome = referee::EpisodeRules{max_steps_}.judge(step_, planner); outcome.over()) {
    end(outcome);
    return;
  }
  if (start.input) {
    close_period();
    decision_.input = std::move(start.input);
    decision_pending_ = true;
    phase_ = Phase::kPlanDue;
    return;
  }
  phase_ = Phase::kPlanned;
}

void Episode::begin_own_steps() {
  std::vector<planning::PlanningInput> inputs;
  due_.clear();
  bool exploring = false;
  for (const planning::RobotStatus& s : fleet_) {
    OwnMap& own = own_.at(s.id);
    auto start = own.planner->begin_step(own.mapper.map(), {s}).value();
    // Asked again at every step: what it sees standing still may open its map.
    own.finished = start.done;
    if (own.finished) continue;
    exploring = true;
    if (start.input) {
      due_.push_back(s.id);
      inputs.push_back(std::move(*start.input));
    }
  }
  const referee::PlannerReport planner{!fleet_.empty() && !exploring, referee::kNoReachableFrontierReason};
  if (const auto outcome = referee::EpisodeRules{max_steps_}.judge(step_, planner); outcome.over()) {
    end(outcome);
    return;
  }
  if (!inputs.empty()) {
    close_period();
    decision_.robot_inputs = std::move(inputs);
    decision_pending_ = true;
    phase_ = Phase::kPlanDue;
    return;
  }
  phase_ = Phase::kPlanned;
}

Result<void> Episode::apply(const planning::Assignment& assignment) {
  if (!decision_pending_) return make_error(ErrorCode::kFailedPrecondition, "episode: no decision is waiting for goals");
  if (decentralised_) {
    if (auto ok = apply_own_plans(assignment); !ok) return ok.error();
  } else if (auto ok = planner_->assign(assignment); !ok) {
    return ok.error();
  }
  decision_pending_ = false;
  decision_.input.reset();  // a few MB a decision: freed, not kept until the next one
  decision_.robot_inputs.clear();
  phase_ = Phase::kPlanned;
  return {};
}

Result<void> Episode::apply_own_plans(const planning::Assignment& a) {
  if (a.goals.size() != due_.size())
    return make_error(ErrorCode::kInvalidArgument, "episode: an assignment of " + std::to_string(a.goals.size()) +
                                                       " goals for the " + std::to_string(due_.size()) +
                                                       " robots whose plans are due");
  for (const auto& g : a.goals)
    if (g && !std::isfinite(g->x + g->y)) return make_error(ErrorCode::kInvalidArgument, "episode: a goal is not finite");
  for (std::size_t k = 0; k < due_.size(); ++k) {
    auto own = own_.find(due_[k]);
    if (own == own_.end()) continue;  // it left while its plan was due
    planning::Assignment one;
    one.goals = {a.goals[k]};
    if (auto ok = own->second.planner->assign(one); !ok) return ok.error();
  }
  due_.clear();
  return {};
}

void Episode::finish_step() {
  std::vector<Action> actions;
  if (decentralised_) {
    for (const planning::RobotStatus& s : fleet_) {
      auto own = own_.find(s.id);
      const bool acting = own != own_.end() && !own->second.finished;
      actions.push_back(acting ? own->second.planner->act(own->second.mapper.map(), {s}).value().front() : Action::kStop);
    }
  } else {
    actions = planner_->act(mapper_->map(), fleet_).value();
  }
  auto t0 = Clock::now();
  std::map<RobotId, Action> by_id;
  for (std::size_t i = 0; i < fleet_.size(); ++i) by_id[fleet_[i].id] = actions[i];
  sim_->step(by_id);
  time_.sim += seconds_since(t0);
  observe_and_map();

  t0 = Clock::now();
  ++step_;
  for (RobotRecord& r : robots_) {
    const auto state = sim_->robot(r.id);
    behaviour_->add(r.id, r.trajectory.back().translation(), state->pose.translation(), goal_of(r.id));
    planning::mark_trajectory(trajectory_, r.trajectory.back().translation(), state->pose.translation());
    r.trajectory.push_back(state->pose);
    r.bumps += state->bumped;
  }
  coverage_->add(mapper_->take_newly_explored());
  const auto& cov = coverage_->coverage();
  coverage_curve_.push_back(cov.percent);
  explored_m2_ = cov.covered_m2;
  time_.bookkeeping += seconds_since(t0);
  phase_ = Phase::kIdle;
  if (const auto outcome = referee::EpisodeRules{max_steps_}.judge(step_); outcome.over()) end(outcome);
}

void Episode::step() {
  if (done_) return;
  if (phase_ == Phase::kIdle) begin_step();
  if (done_) return;
  if (phase_ == Phase::kPlanDue)
    apply(decision_.input ? policy_->plan(*decision_.input) : joined(policy_->plan_all(decision_.inputs()))).value();
  finish_step();
}

const Decision& Episode::step_until_decision() {
  for (;;) {
    if (decision_pending_) return decision_;
    if (done_) {
      if (!closed_) {
        closed_ = true;
        return decision_;
      }
      const bool terminated = decision_.terminated, truncated = decision_.truncated;
      decision_ = Decision{};
      decision_.terminated = terminated;
      decision_.truncated = truncated;
      return decision_;
    }
    if (phase_ == Phase::kIdle) begin_step();
    if (phase_ == Phase::kPlanned && !done_) finish_step();
  }
}

EpisodeResult Episode::run(const std::function<void(int, double)>& progress) {
  while (!done_) {
    step();
    if (progress && (step_ % 25 == 0 || done_)) progress(step_, coverage_curve_.back());
  }
  return result();
}

EpisodeResult Episode::result() const {
  EpisodeResult r;
  r.scene = sim_->scene().name;
  r.scene_area_m2 = sim_->scene().explorable_area_m2;
  r.planner = policy_->name();
  r.seed = options_.config.seed;
  r.steps = step_;
  const auto cov = referee::coverage(mapper_->map(), sim_->scene());
  r.coverage_pct = cov.percent;
  r.explored_m2 = cov.covered_m2;
  r.terminated_by = done_ ? terminated_by_ : "running";
  r.reward = reward_;
  r.decisions = std::max(decisions_, 0);
  const auto stats = planner_stats();
  r.global_plan_ms_mean = stats.plans ? stats.plan_s * 1e3 / stats.plans : 0.0;
  r.global_plans = stats.plans;
  r.goals_given_up = stats.goals_given_up;
  r.coverage_curve = coverage_curve_;
  r.behaviour = behaviour_->behaviour();
  r.robot_records = departed_;
  r.robot_records.insert(r.robot_records.end(), robots_.begin(), robots_.end());
  for (auto& rec : r.robot_records)
    if (const planning::FleetPlanner* planner = planner_of(rec.id)) rec.goals = planner->goals_given(rec.id);
  std::sort(r.robot_records.begin(), r.robot_records.end(),
            [](const RobotRecord& a, const RobotRecord& b) { return a.joined_step < b.joined_step; });
  r.robots = static_cast<int>(r.robot_records.size());
  for (const auto& rec : r.robot_records) r.bumps += rec.bumps;
  return r;
}

}  // namespace comap::episode
