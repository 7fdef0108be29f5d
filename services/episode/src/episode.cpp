#include "comap/episode/episode.hpp"

#include <algorithm>
#include <limits>
#include <map>

#include "comap/mapping/frontiers.hpp"

namespace comap::episode {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

mapping::Intrinsics intrinsics_of(const sim::CameraModel& c) { return {c.width, c.height, c.fx, c.fy, c.cx, c.cy}; }

}  // namespace

struct Episode::Robot {
  RobotRecord record;
  planning::Navigator navigator;
  std::optional<Point2> goal;
  std::vector<Point2> past_positions;  // at each earlier planning cycle
  bool arrived{false};                 // reached its goal this step (it was not there the step before)
  bool at_goal{false};
  double closest{0};                   // the nearest it has been to its goal
  int stalled{0};                      // steps since it last got closer
};

Episode::Episode(Scene scene, const EpisodeOptions& options)
    : options_(options),
      sim_(std::move(scene), options.config),
      mapper_(sim_.scene().map_geometry(options.config.map.size_cells), options.config.mapping, options.config.robot),
      planner_(planning::make_global_planner(options.global_planner, options.config.seed)) {
  (void)planning::make_local_planner(options_.local_planner, {});  // an unknown name fails here, before any robot
  const auto& e = options_.config.episode;
  max_steps_ = options_.max_steps > 0 ? options_.max_steps
               : sim_.scene().explorable_area_m2 > e.large_scene_m2 ? e.max_steps_large
                                                                     : e.max_steps;
  for (int i = 0; i < e.robots; ++i) add_robot().value();
  observe_and_map();
  coverage_curve_.push_back(coverage_pct());
}

Episode::~Episode() = default;

Episode::Robot* Episode::find(const RobotId& id) {
  for (auto& r : robots_)
    if (r->record.id == id) return r.get();
  return nullptr;
}

Result<RobotId> Episode::add_robot(const sim::SpawnRequest& request) {
  auto id = sim_.add_robot(request);
  if (!id) return id.error();
  const Pose2 pose = sim_.robot(*id)->pose;
  if (auto ok = mapper_.add_robot(*id, pose); !ok) {
    (void)sim_.remove_robot(*id);
    return ok.error();
  }
  const auto& c = options_.config;
  auto robot = std::make_unique<Robot>(Robot{
      {*id, step_, -1, {pose}, {}, 0},
      planning::Navigator(planning::make_local_planner(options_.local_planner, planning::LocalPlannerOptions::from(c)),
                          c.planning.controller_threshold_deg),
      std::nullopt,
      {},
      false,
      false,
      0.0,
      0});
  robots_.push_back(std::move(robot));
  return *id;
}

Result<void> Episode::remove_robot(const RobotId& id) {
  auto it = std::find_if(robots_.begin(), robots_.end(), [&](const auto& r) { return r->record.id == id; });
  if (it == robots_.end()) return make_error(ErrorCode::kNotFound, "episode: no robot '" + id.str() + "'");
  (void)sim_.remove_robot(id);
  (void)mapper_.remove_robot(id);
  (*it)->record.left_step = step_;
  departed_.push_back(std::move((*it)->record));
  robots_.erase(it);  // its goal is free for the others at the next plan
  return {};
}

std::optional<Point2> Episode::goal_of(const RobotId& id) const {
  for (const auto& r : robots_)
    if (r->record.id == id) return r->goal;
  return std::nullopt;
}

double Episode::coverage_pct() const { return mapping::coverage(mapper_.map(), sim_.scene()).percent; }

void Episode::observe_and_map() {
  auto t0 = Clock::now();
  auto obs = sim_.observe();
  time_.sim += seconds_since(t0);
  t0 = Clock::now();
  std::vector<mapping::DepthFrame> frames;
  const auto k = intrinsics_of(sim_.camera());
  for (auto& o : obs) frames.push_back({o.id, o.step, o.pose, o.camera.height_m, k, std::move(o.depth)});
  mapper_.integrate_all(frames);
  time_.mapping += seconds_since(t0);
}

void Episode::global_plan() {
  const auto t0 = Clock::now();
  std::vector<planning::RobotInput> inputs;
  for (const auto& r : robots_) inputs.push_back({r->record.id, sim_.robot(r->record.id)->pose});
  planning::PrepareOptions prep{options_.config.robot.radius_m, options_.config.mapping, given_up_};
  planning::PlanningInput in = planning::prepare_planning_input(mapper_.map(), inputs, prep);
  for (std::size_t i = 0; i < robots_.size(); ++i) in.past_positions[i] = robots_[i]->past_positions;
  in.past_goals = past_goals_;
  in.cycle = cycle_;
  if (!in.any_frontier_reachable()) {
    done_ = true;
    terminated_by_ = "no_reachable_frontier";
    time_.global_planning += seconds_since(t0);
    return;
  }
  const planning::Assignment a = planner_->plan(in);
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
      r.record.goals.push_back(*r.goal);
      past_goals_.push_back(*r.goal);
    }
  }
  const double s = seconds_since(t0);
  time_.global_planning += s;
  plan_ms_total_ += s * 1e3;
  ++plans_;
  ++cycle_;
  last_plan_step_ = step_;
  plan_due_ = false;
}

void Episode::step() {
  if (done_) return;
  const int period = options_.config.planning.global_period_steps;
  const bool idle = options_.replan_when_idle &&
                    std::any_of(robots_.begin(), robots_.end(), [](const auto& r) { return r->arrived; });
  if (!robots_.empty() && (plan_due_ || last_plan_step_ < 0 || step_ - last_plan_step_ >= period || idle)) {
    global_plan();
    if (done_) return;
  }

  auto t0 = Clock::now();
  std::map<RobotId, Action> actions;
  for (auto& r : robots_) {
    const auto state = sim_.robot(r->record.id);
    const Action a = r->navigator.next_action(mapper_.map(), state->pose, state->bumped, r->goal, {});
    // Arriving at its goal (not being there) asks for an early plan, once.
    const bool was_there = r->at_goal;
    r->at_goal = r->navigator.at_goal();
    r->arrived = r->at_goal && !was_there;
    actions[r->record.id] = a;
  }
  time_.local_planning += seconds_since(t0);

  t0 = Clock::now();
  sim_.step(actions);
  time_.sim += seconds_since(t0);
  observe_and_map();

  t0 = Clock::now();
  ++step_;
  for (auto& r : robots_) {
    const auto state = sim_.robot(r->record.id);
    r->record.trajectory.push_back(state->pose);
    r->record.bumps += state->bumped;
  }
  // Goals a robot no longer gets closer to are given up.
  for (auto& r : robots_) {
    if (!r->goal) continue;
    const double d = (sim_.robot(r->record.id)->pose.translation() - *r->goal).norm();
    if (d < r->closest - 0.1) {
      r->closest = d;
      r->stalled = 0;
    } else if (++r->stalled >= options_.give_up_after_steps) {
      given_up_.push_back(*r->goal);
      r->goal.reset();
      plan_due_ = true;
    }
  }
  coverage_curve_.push_back(coverage_pct());
  time_.bookkeeping += seconds_since(t0);
  if (step_ >= max_steps_) {
    done_ = true;
    terminated_by_ = "horizon";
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
  r.scene = sim_.scene().name;
  r.scene_area_m2 = sim_.scene().explorable_area_m2;
  r.planner = options_.global_planner;
  r.seed = options_.config.seed;
  r.steps = step_;
  const auto cov = mapping::coverage(mapper_.map(), sim_.scene());
  r.coverage_pct = cov.percent;
  r.explored_m2 = cov.covered_m2;
  r.terminated_by = done_ ? terminated_by_ : "running";
  r.global_plan_ms_mean = plans_ ? plan_ms_total_ / plans_ : 0.0;
  r.global_plans = plans_;
  r.goals_given_up = static_cast<int>(given_up_.size());
  r.coverage_curve = coverage_curve_;
  r.robot_records = departed_;
  for (const auto& robot : robots_) r.robot_records.push_back(robot->record);
  std::sort(r.robot_records.begin(), r.robot_records.end(),
            [](const RobotRecord& a, const RobotRecord& b) { return a.joined_step < b.joined_step; });
  r.robots = static_cast<int>(r.robot_records.size());
  for (const auto& rec : r.robot_records) r.bumps += rec.bumps;
  return r;
}

}  // namespace comap::episode
