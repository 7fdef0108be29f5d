#include "comap/episode/episode.hpp"

#include <algorithm>
#include <limits>
#include <map>

#include "comap/referee/coverage.hpp"
#include "comap/referee/rules.hpp"

namespace comap::episode {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

mapping::Intrinsics intrinsics_of(const sim::CameraModel& c) { return {c.width, c.height, c.fx, c.fy, c.cx, c.cy}; }

}  // namespace

Episode::Episode(Scene scene, const EpisodeOptions& options)
    : options_(options),
      sim_(std::move(scene), options.config),
      mapper_(sim_.scene().map_geometry(options.config.map.size_cells), options.config.mapping, options.config.robot),
      planner_(options.planner_options()) {
  max_steps_ = referee::horizon_steps(options_.config.episode, sim_.scene().explorable_area_m2, options_.max_steps);
  for (int i = 0; i < options_.config.episode.robots; ++i) add_robot().value();
  observe_and_map();
  coverage_curve_.push_back(coverage_pct());
}

Episode::~Episode() = default;

Result<RobotId> Episode::add_robot(const sim::SpawnRequest& request) {
  auto id = sim_.add_robot(request);
  if (!id) return id.error();
  const Pose2 pose = sim_.robot(*id)->pose;
  if (auto ok = mapper_.add_robot(*id, pose); !ok) {
    (void)sim_.remove_robot(*id);
    return ok.error();
  }
  robots_.push_back({*id, step_, -1, {pose}, {}, 0});
  return *id;
}

Result<void> Episode::remove_robot(const RobotId& id) {
  auto it = std::find_if(robots_.begin(), robots_.end(), [&](const RobotRecord& r) { return r.id == id; });
  if (it == robots_.end()) return make_error(ErrorCode::kNotFound, "episode: no robot '" + id.str() + "'");
  (void)sim_.remove_robot(id);
  (void)mapper_.remove_robot(id);
  it->left_step = step_;
  departed_.push_back(std::move(*it));
  robots_.erase(it);  // the planner frees its goal at the next step
  return {};
}

std::optional<Point2> Episode::goal_of(const RobotId& id) const {
  const bool here = std::any_of(robots_.begin(), robots_.end(), [&](const RobotRecord& r) { return r.id == id; });
  return here ? planner_.goal_of(id) : std::nullopt;
}

double Episode::coverage_pct() const { return referee::coverage(mapper_.map(), sim_.scene()).percent; }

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

void Episode::step() {
  if (done_) return;
  std::vector<planning::RobotStatus> fleet;
  for (const RobotRecord& r : robots_) {
    const auto state = sim_.robot(r.id);
    fleet.push_back({r.id, state->pose, state->bumped});
  }
  const auto before = planner_.stats();
  const planning::FleetDecision decision = planner_.decide(mapper_.map(), fleet).value();
  time_.global_planning += planner_.stats().global_planning_s - before.global_planning_s;
  time_.local_planning += planner_.stats().local_planning_s - before.local_planning_s;
  if (const auto end = referee::EpisodeRules{max_steps_}.judge(step_, {decision.done, decision.reason}); end.over()) {
    done_ = true;
    terminated_by_ = end.reason;
    return;
  }

  auto t0 = Clock::now();
  std::map<RobotId, Action> actions;
  for (std::size_t i = 0; i < fleet.size(); ++i) actions[fleet[i].id] = decision.actions[i];
  sim_.step(actions);
  time_.sim += seconds_since(t0);
  observe_and_map();

  t0 = Clock::now();
  ++step_;
  for (RobotRecord& r : robots_) {
    const auto state = sim_.robot(r.id);
    r.trajectory.push_back(state->pose);
    r.bumps += state->bumped;
  }
  coverage_curve_.push_back(coverage_pct());
  time_.bookkeeping += seconds_since(t0);
  if (const auto end = referee::EpisodeRules{max_steps_}.judge(step_); end.over()) {
    done_ = true;
    terminated_by_ = end.reason;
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
  const auto cov = referee::coverage(mapper_.map(), sim_.scene());
  r.coverage_pct = cov.percent;
  r.explored_m2 = cov.covered_m2;
  r.terminated_by = done_ ? terminated_by_ : "running";
  const auto& stats = planner_.stats();
  r.global_plan_ms_mean = stats.plans ? stats.plan_s * 1e3 / stats.plans : 0.0;
  r.global_plans = stats.plans;
  r.goals_given_up = stats.goals_given_up;
  r.coverage_curve = coverage_curve_;
  r.robot_records = departed_;
  r.robot_records.insert(r.robot_records.end(), robots_.begin(), robots_.end());
  for (auto& rec : r.robot_records) rec.goals = planner_.goals_given(rec.id);
  std::sort(r.robot_records.begin(), r.robot_records.end(),
            [](const RobotRecord& a, const RobotRecord& b) { return a.joined_step < b.joined_step; });
  r.robots = static_cast<int>(r.robot_records.size());
  for (const auto& rec : r.robot_records) r.bumps += rec.bumps;
  return r;
}

}  // namespace comap::episode
