// comap-planner: the planning service. Keeps a copy of the fused map
// (map/snapshot, then map/updates), and at every step of sim/clock runs the
// fleet planner on it with the robots' poses (state/pose): global goals on
// plan/goals at each planning cycle, an action per robot on control/actions
// (both in the robot's partition, robot/ID), and its status on plan/status
// (done once no frontier is reachable).
//
// The robots are those the tick lists, in its order. A robot that joins gets
// a goal at once; one that leaves frees its goal for the others. Restarted
// mid-run, the service starts from the latest snapshot and the next tick.
//
// With the learned planner it follows train/policy: a newer policy of its
// architecture is taken between two steps, so the next planning cycle plans
// with it and no step waits; one it cannot use is refused with one line and
// the policy it had stays. plan/status and services/health say which policy
// it plans with, and since which cycle.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <map>
#include <optional>
#include <set>

#include "comap/core/version.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/map_replica.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/neural/register.hpp"
#include "comap/planning/fleet_planner.hpp"
#include "comap/planning/global_planner.hpp"
#include "comap/planning/local_planner.hpp"

using namespace std::chrono_literals;

namespace comap {
namespace {

struct PlannerArgs {
  dds::NodeArgs node;
  std::string planner{"coscan"};
  std::string local_planner{"fmm"};
  std::uint64_t seed{1};
  bool realtime{false};
};

class PlannerService {
 public:
  PlannerService(const PlannerArgs& args, const Config& config)
      : args_(args),
        options_{config, args.planner, args.local_planner},
        participant_(args.node.domain, "comap-planner", args.node.profile),
        health_(participant_, "planner", "planner", args.node.health_every, &rejected_) {
    namespace t = dds::topics;
    if (args.planner == "neural") {  // one instance for every episode, its policy replaceable
      policy_ = neural::make_policy_planner(config);
      options_.planner = policy_;
      policy_r_ = std::make_unique<dds::Reader<msg::PolicyUpdatePubSubType>>(participant_, t::kPolicy, t::policy());
    }
    planning::FleetPlanner check(options_);  // an unknown planner name fails here, at start
    if (check.global_planner().decentralised())
      throw Exception(ErrorCode::kInvalidArgument,
                      "comap-planner: '" + args.planner + "' plans each robot alone on the map it builds itself, " +
                          "and the mapping service fuses every robot's frames into one map: run it in process " +
                          "(comap eval, comap demo --inproc)");
    goals_w_.emplace(participant_, t::kGoals, t::state_stream());
    actions_w_.emplace(participant_, t::kActions, t::steps());
    status_w_ = std::make_unique<dds::Writer<msg::PlannerStatusPubSubType>>(participant_, t::kPlannerStatus, t::steps());
    clock_r_ = std::make_unique<dds::Reader<msg::SimTickPubSubType>>(participant_, t::kClock, t::steps());
    pose_r_ = std::make_unique<dds::Reader<msg::RobotPosePubSubType>>(participant_, t::kPose, t::poses(args.realtime));
    episode_r_ = std::make_unique<dds::Reader<msg::EpisodeStatusPubSubType>>(participant_, t::kEpisode,
                                                                             t::state_stream());
    pose_waiter_.add(*pose_r_);
  }

  int run() {
    watch();
    while (!dds::stop_requested()) {
      take_policy();
      take_episode();
      take_map_and_poses();
      // Only the newest tick is decided. In lockstep the simulator sends the
      // next tick once this one is answered, so an older tick is one it gave
      // up waiting for (or, after a restart, history); in real time its
      // actions would come too late.
      while (auto t = dds::take_checked_sample(*clock_r_, rejected_))
        if (sim_.admit(t->info, rejected_, "sim/clock step " + std::to_string(t->data->step()))) tick_ = std::move(*t->data);
      waiting_for_poses_ = false;
      if (tick_ && decide_guarded(*tick_)) tick_.reset();
      if (!map_) health_.report(0, 0, "waiting", rejected_.count(), "waiting for an episode on sim/episode");
      health_.update_rejected(rejected_.count());
      (waiting_for_poses_ ? pose_waiter_ : *waiter_).wait(5ms);
    }
    return 0;
  }

 private:
  /// Sleeps until what completes a step may be in. In lockstep that is the
  /// map: the tick comes before it (the mapping service waits for it), and
  /// so do the poses, as a rule (the simulator sends them right after the
  /// tick), so waking on each of them would only cost wake-ups; a step whose
  /// map is in and a pose is not waits on the poses (pose_waiter_). In real
  /// time the tick: the map may lag. The 5 ms timeout of the wait covers any
  /// other order.
  void watch() {
    waiter_.emplace();
    if (args_.realtime) waiter_->add(*clock_r_);
    waiter_->add(*episode_r_);
    if (map_) map_->watch_with(*waiter_);
  }

  void take_episode() {
    while (auto s = dds::take_checked_sample(*episode_r_, rejected_)) {
      const auto& e = s->data;
      if (!sim_.admit(s->info, rejected_, "sim/episode " + std::to_string(e->episode()))) continue;
      if (map_ && e->episode() == episode_) {
        if (e->done()) done_ = true;
        continue;
      }
      if (map_ && e->episode() < episode_) continue;  // an older episode's
      auto g = dds::from_msg(e->map_frame(), "sim/episode " + std::to_string(e->episode()));
      if (!g) {
        rejected_.reject(dds::reason::kOutOfRange, g.error().message, dds::sender_of(s->info));
        continue;
      }
      waiter_.reset();  // it holds the old follower's readers' conditions
      map_.reset();
      map_.emplace(participant_, "planner", *g, e->episode());
      watch();
      fleet_.emplace(options_);
      policy_since_cycle_ = 0;  // the policy in use plans this episode from its first cycle
      episode_ = e->episode();
      done_ = e->done();
      poses_.erase(poses_.begin(), poses_.lower_bound({episode_, 0}));  // a newer episode's poses stay
      latest_.clear();
      if (tick_ && tick_->episode() < episode_) tick_.reset();  // one of this episode may have come first
      last_step_ = -1;
      spdlog::info("episode {} on {}: planning with {} ({} local planner)", episode_, e->scene(), args_.planner,
                   args_.local_planner);
    }
  }

  /// Between two steps: the newest policy on train/policy, if it is newer
  /// than the one in use and fits.
  void take_policy() {
    if (!policy_r_) return;
    while (auto s = dds::take_checked_sample(*policy_r_, rejected_)) {
      const msg::PolicyUpdate& p = *s->data;
      const std::string what = "train/policy version " + std::to_string(p.version()) + " from '" + p.origin() + "'";
      if (p.version() <= policy_->policy_version()) {
        rejected_.reject(dds::reason::kStale, what + ": not newer than version " +
                                                  std::to_string(policy_->policy_version()) + " in use",
                         dds::sender_of(s->info));
        continue;
      }
      if (p.architecture() != policy_->architecture()) {
        rejected_.reject(dds::reason::kRefused, what + " is for architecture '" + p.architecture() + "', this planner's is '" +
                                                    policy_->architecture() + "'; the policy in use stays",
                         dds::sender_of(s->info));
        continue;
      }
      try {
        policy_->use_policy(p.model(), p.version(), what);
      } catch (const std::exception& e) {
        rejected_.reject(dds::reason::kRefused, std::string(e.what()) + "; the policy in use stays", dds::sender_of(s->info));
        continue;
      }
      policy_since_cycle_ = fleet_ ? fleet_->cycle() : 0;
      spdlog::info("{}: in use from planning cycle {}", what, policy_since_cycle_);
      report_health();
    }
  }

  void take_map_and_poses() {
    // Before the first episode is known, poses stay in the reader: taken now,
    // they would be cleared when it comes, and lockstep never sends them again.
    if (!map_) return;
    while (auto s = dds::take_checked_sample(*pose_r_, rejected_)) {
      const auto& p = s->data;
      const std::string what = "state/pose from '" + p->robot_id() + "' step " + std::to_string(p->step());
      if (!sim_.admit(s->info, rejected_, what)) continue;
      const RobotId id(p->robot_id());  // checked: the id and the pose are good
      auto pose = dds::from_msg(p->pose(), what);
      if (p->episode() < episode_) continue;  // an episode that is over
      poses_[{p->episode(), p->step()}][id] = {id, *pose, p->bumped()};
      if (p->episode() != episode_) continue;
      if (auto& last = latest_[id]; p->step() >= last.first) last = {p->step(), {id, *pose, p->bumped()}};
    }
    if (map_) map_->poll(rejected_);
  }

  /// try_decide, with what a library throws for this step reported: the
  /// step is given up (its robots stop, or keep their last action in real
  /// time) and the service goes on.
  bool decide_guarded(const msg::SimTick& tick) {
    try {
      return try_decide(tick, args_.realtime);
    } catch (const std::exception& e) {
      rejected_.reject(dds::reason::kFailed, "step " + std::to_string(tick.step()) + ": deciding failed: " + e.what());
      last_step_ = std::max(last_step_, static_cast<int>(tick.step()));
      return true;
    }
  }

  /// Decides the step of `tick` once its map and every listed robot's pose
  /// are in (`force`: decide with what there is). False: wait.
  bool try_decide(const msg::SimTick& tick, bool force) {
    if (!map_ || tick.episode() > episode_) return false;  // its sim/episode sample is on the way
    if (tick.episode() < episode_ || static_cast<int>(tick.step()) <= last_step_) return true;  // over, or a repeat
    if (tick.last() || done_) return true;  // the horizon: nothing to decide
    const int step = static_cast<int>(tick.step());
    auto& poses = poses_[{tick.episode(), tick.step()}];
    std::vector<planning::RobotStatus> robots;
    std::size_t have = 0;
    for (const std::string& name : tick.robots_alive()) {
      if (auto it = poses.find(RobotId(name)); it != poses.end()) {
        robots.push_back(it->second);
        ++have;
      } else if (auto l = latest_.find(RobotId(name)); l != latest_.end()) {
        robots.push_back(l->second.second);  // its pose of this step was lost: the latest one stands in
      }
    }
    const dds::MapReplica& replica = map_->replica();
    const bool complete = replica.step() >= step && have == tick.robots_alive().size();
    if (replica.step() < step) map_->expect(step);
    waiting_for_poses_ = !force && replica.step() >= step && !complete;
    if (!complete && !force) {
      spdlog::debug("step {}: waiting for {} (map at step {}, {} of {} poses)", step,
                    replica.step() < step ? "the map" : "poses", replica.step(), have, tick.robots_alive().size());
      return false;
    }
    if (!complete)  // in real time the map of a step comes after its tick, by design
      spdlog::log(args_.realtime ? spdlog::level::debug : spdlog::level::warn, "step {}: deciding without {}", step,
                  replica.step() < step ? "its map" : "every pose");

    auto decision = fleet_->decide(replica.map(), robots);
    last_step_ = step;
    poses_.erase(poses_.begin(), poses_.upper_bound({episode_, tick.step()}));
    if (!decision) {
      rejected_.reject(dds::reason::kFailed, "step " + std::to_string(step) + ": " + decision.error().message);
      return true;
    }
    for (std::size_t i = 0; i < decision->actions.size(); ++i) {
      msg::ActionCommand a;
      a.robot_id(robots[i].id.str());
      a.episode(episode_);
      a.step(tick.step());
      a.action(dds::to_msg(decision->actions[i]));
      actions_w_->write(a);
    }
    const std::set<std::string> alive(tick.robots_alive().begin(), tick.robots_alive().end());
    actions_w_->keep_only(alive);  // a robot that left: its partition's writers go
    goals_w_->keep_only(alive);
    const auto& stats = fleet_->stats();
    msg::PlannerStatus s;
    s.episode(episode_);
    s.step(tick.step());
    s.cycle(static_cast<std::uint32_t>(fleet_->cycle()));
    s.done(decision->done);
    s.reason(decision->reason);
    s.plans(static_cast<std::uint32_t>(stats.plans));
    s.plan_ms_total(stats.plan_s * 1e3);
    s.goals_given_up(static_cast<std::uint32_t>(stats.goals_given_up));
    if (policy_) {
      s.policy_version(policy_->policy_version());
      s.policy_since_cycle(static_cast<std::uint32_t>(policy_since_cycle_));
    }
    status_w_->write(s);
    // The goals after the status: the simulator steps on the actions and the
    // status, and need not wait for these.
    if (decision->planned && !decision->done) publish_goals(robots, step);
    if (decision->done) done_ = true;
    last_health_step_ = tick.step();
    last_robot_count_ = robots.size();
    report_health();
    return true;
  }

  void report_health() {
    if (!fleet_) return;
    const auto& stats = fleet_->stats();
    const std::string policy =
        policy_ ? ", policy v" + std::to_string(policy_->policy_version()) + " since cycle " + std::to_string(policy_since_cycle_)
                : "";
    char detail[200];
    std::snprintf(detail, sizeof detail, "%zu robots, cycle %d, %d plans of %.1f ms on average%s%s", last_robot_count_,
                  fleet_->cycle(), stats.plans, stats.plans ? stats.plan_s * 1e3 / stats.plans : 0.0, policy.c_str(),
                  done_ ? ", no reachable frontier" : "");
    health_.report(episode_, last_health_step_, done_ ? "done" : "running", rejected_.count(), detail);
  }

  void publish_goals(const std::vector<planning::RobotStatus>& robots, int step) {
    for (const auto& r : robots) {
      msg::GoalAssignment g;
      g.robot_id(r.id.str());
      g.episode(episode_);
      g.cycle(static_cast<std::uint32_t>(fleet_->cycle()));
      g.step(static_cast<std::uint32_t>(step));
      const auto goal = fleet_->goal_of(r.id);
      g.has_goal(goal.has_value());
      if (goal) g.goal(dds::to_msg(*goal));
      g.planner(args_.planner);
      goals_w_->write(g);
    }
  }

  PlannerArgs args_;
  planning::FleetPlannerOptions options_;
  dds::Participant participant_;
  dds::Health health_;
  dds::Rejections rejected_;
  dds::Authority sim_{participant_, "simulator"};  // whose episode, clock and poses are heard
  std::optional<dds::topics::RobotWriters<msg::GoalAssignmentPubSubType>> goals_w_;  // each robot's in its partition
  std::optional<dds::topics::RobotWriters<msg::ActionCommandPubSubType>> actions_w_;
  std::unique_ptr<dds::Writer<msg::PlannerStatusPubSubType>> status_w_;
  std::unique_ptr<dds::Reader<msg::SimTickPubSubType>> clock_r_;
  std::unique_ptr<dds::Reader<msg::RobotPosePubSubType>> pose_r_;
  std::unique_ptr<dds::Reader<msg::EpisodeStatusPubSubType>> episode_r_;
  std::unique_ptr<dds::Reader<msg::PolicyUpdatePubSubType>> policy_r_;  // with the learned planner only
  std::shared_ptr<neural::PolicyPlanner> policy_;
  int policy_since_cycle_{0};
  std::uint32_t last_health_step_{0};  // the step and fleet of the last health report
  std::size_t last_robot_count_{0};
  std::optional<dds::MapFollower> map_;
  std::optional<dds::Waiter> waiter_;
  dds::Waiter pose_waiter_;        // a step whose map is in waits for its poses on this one
  bool waiting_for_poses_{false};
  std::optional<planning::FleetPlanner> fleet_;
  std::optional<msg::SimTick> tick_;  // the newest, not yet decided
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::map<RobotId, planning::RobotStatus>> poses_;  // by episode, step
  std::map<RobotId, std::pair<std::uint32_t, planning::RobotStatus>> latest_;  // the newest pose of each robot
  std::uint32_t episode_{0};
  int last_step_{-1};
  bool done_{false};
};

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  comap::neural::register_neural_planner();
  comap::PlannerArgs args;
  CLI::App app{"comap-planner: the planning service (map and poses in, goals and actions out)"};
  // Every option's default in --help; set before the options are added.
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", comap::version_line("comap-planner"));
  args.node.add_to(app);
  app.add_option("--planner", args.planner,
                 "global planner: " + CLI::detail::join(comap::planning::global_planner_names(), ", "));
  app.add_option("--local-planner", args.local_planner,
                 "local planner: " + CLI::detail::join(comap::planning::local_planner_names(), ", "));
  app.add_option("--seed", args.seed, "seed of the planners (the config's seed)")->check(comap::dds::seed_validator());
  app.add_flag("--realtime", args.realtime,
               "the simulator runs in real time: poses best effort, and only the latest tick is decided");
  CLI11_PARSE(app, argc, argv);
  return comap::dds::run_node(
      "comap-planner", args.node,
      [&](const comap::Config& config) {
        comap::PlannerService service(args, config);
        return service.run();
      },
      [&](comap::Config& config) {  // --seed when given, else the config's
        if (app.get_option("--seed")->count()) config.seed = args.seed;
      });
}
