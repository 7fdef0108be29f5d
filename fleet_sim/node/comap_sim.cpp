// comap-sim: the fleet simulator as a DDS service.
//
// Publishes every robot (fleet/robots), its pose and depth at every step
// (state/pose, sensor/depth), then sim/clock; takes control/actions; spawns
// and removes robots on fleet/spawn and fleet/remove (answering on
// fleet/reply); gives a body to every robot that a process of its own
// announces on fleet/robots, for as long as that process lives; keeps a copy of the map from map/updates to publish the
// coverage on sim/episode.
//
// The episode's rules are comap::referee's, the same the in-process episode
// runs by: the horizon, how an episode ends, the coverage, episode k of
// --episodes with seed + k, and the lockstep barrier. Lockstep (the default):
// after step t's observations the simulator waits for the map of step t and,
// from the planner, plan/status and an action for every robot; a robot
// without an action after --lockstep-timeout stops for that step. Real time
// (--mode realtime): a step every 1/--rate-hz seconds with each robot's
// latest action. This file feeds the referee what comes in over DDS and does
// what it says.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "comap/core/version.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/map_replica.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/roster.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "comap/referee/coverage.hpp"
#include "comap/referee/rules.hpp"
#include "comap/referee/step_barrier.hpp"
#include "comap/sim/fleet_sim.hpp"
#include "comap/sim/scene_generator.hpp"
#include "comap/sim/scene_source.hpp"

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace comap {
namespace {

struct SimArgs {
  dds::NodeArgs node;
  std::string scene{"gibson-large:1"};
  std::uint64_t seed{1};
  int robots{-1};  // -1: config episode.robots
  int max_steps{0};
  std::string mode{"lockstep"};
  double rate_hz{5.0};
  double lockstep_timeout_s{10.0};
  double wait_services_s{60.0};
  std::uint32_t episode{0};
  int episodes{1};
};

class SimService {
 public:
  SimService(const SimArgs& args, Config config)
      : args_(args),
        config_(std::move(config)),
        participant_(args.node.domain, "comap-sim", args.node.profile),
        health_(participant_, "sim", "sim", args.node.health_every, &rejected_),
        realtime_(args.mode == "realtime"),
        series_{config_.seed, args.episode, args.episodes} {
    namespace t = dds::topics;
    const dds::EndpointQos stream = t::stream(), steps = t::steps();
    robots_w_ = std::make_unique<dds::Writer<msg::RobotInfoPubSubType>>(participant_, t::kRobots, t::presence());
    pose_w_ = std::make_unique<dds::Writer<msg::RobotPosePubSubType>>(participant_, t::kPose, t::poses(realtime_));
    depth_w_ = std::make_unique<dds::Writer<msg::DepthFramePubSubType>>(participant_, t::kDepth, t::sensors(realtime_));
    clock_w_ = std::make_unique<dds::Writer<msg::SimTickPubSubType>>(participant_, t::kClock, steps);
    episode_w_ = std::make_unique<dds::Writer<msg::EpisodeStatusPubSubType>>(
        participant_, t::kEpisode, t::state_stream());
    reply_w_ = std::make_unique<dds::Writer<msg::FleetReplyPubSubType>>(participant_, t::kFleetReply, stream);
    spawn_r_ = std::make_unique<dds::Reader<msg::SpawnRequestPubSubType>>(participant_, t::kSpawn, stream);
    remove_r_ = std::make_unique<dds::Reader<msg::RemoveRequestPubSubType>>(participant_, t::kRemove, stream);
    actions_r_ = std::make_unique<dds::Reader<msg::ActionCommandPubSubType>>(participant_, t::kActions,
                                                                         t::in(steps, t::kEveryRobot));
    status_r_ = std::make_unique<dds::Reader<msg::PlannerStatusPubSubType>>(participant_, t::kPlannerStatus, steps);
  }

  int run() {
    for (int k = 0;; ++k) {
      begin_episode(series_.episode(k));
      publish_status(false, "");  // the map frame, for the services
      if (k == 0 && !wait_for_services()) return 1;
      const referee::Outcome outcome = run_episode();
      if (!series_.continues_after(k, outcome)) return finish(outcome.reason);
      publish_status(true, outcome.reason);
      spdlog::info("episode {} over at step {}: {} ({})", episode_, step_, outcome.reason,
                   referee::to_string(outcome.ending));
    }
  }

 private:
  /// Episode k of the series: the scene again, spawns and noise from its
  /// seed, the initial robots; robots that joined (through fleet/spawn, or
  /// announced by processes of their own) stay in the fleet.
  void begin_episode(const referee::EpisodeSeries::Entry& e) {
    config_.seed = e.seed;
    episode_ = e.number;
    std::set<RobotId> before;
    if (sim_)
      for (const RobotId& id : sim_->robot_ids()) before.insert(id);
    sim_.emplace(sim::resolve_scene(args_.scene, config_).build(), config_);
    waiter_.reset();  // it holds the old map follower's conditions
    map_.emplace(participant_, "sim", sim_->scene().map_geometry(config_.map.size_cells), episode_);
    // Woken by what completes a step, not by every input: the planner writes
    // plan/status after its actions, so one wake-up a step instead of one per
    // robot. The map wakes it for the last step, which wants no actions. The
    // 5 ms timeout of the wait covers any other order.
    waiter_.emplace();
    waiter_->add(*status_r_);
    map_->watch_with(*waiter_);
    step_ = 0;
    rules_ = referee::EpisodeRules::for_scene(config_.episode, sim_->scene().explorable_area_m2, args_.max_steps);
    const int robots = args_.robots >= 0 ? args_.robots : config_.episode.robots;
    for (int i = 0; i < robots; ++i) {
      auto id = sim_->add_robot();
      if (!id) throw Exception(id.error());
      announce(*id);
      before.erase(*id);
    }
    for (const RobotId& id : external_) {
      sim::SpawnRequest req;
      req.id = id;
      if (auto ok = sim_->add_robot(req); !ok) rejected_.reject(dds::reason::kRefused, "robot '" + id.str() + "': " + ok.error().message);
      before.erase(id);
    }
    // Joined the last episode through fleet/spawn: a fleet that stays up
    // keeps them, placed anew like the others.
    for (const RobotId& id : before) {
      sim::SpawnRequest req;
      req.id = id;
      if (auto ok = sim_->add_robot(req); ok) {
        announce(id);
        continue;
      }
      spdlog::warn("robot '{}' joined episode {} but finds no place in episode {}; it leaves", id.str(), episode_ - 1,
                   episode_);
      msg::RobotInfo info;
      info.robot_id(id.str());
      robots_w_->dispose(info);
    }
    barrier_.emplace(episode_, realtime_ ? referee::StepBarrier::Mode::kRealtime : referee::StepBarrier::Mode::kLockstep,
                     std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(args_.lockstep_timeout_s)),
                     sim_->robot_ids());
    spdlog::info("episode {}: scene {}, {:.1f} m² explorable, horizon {} steps, {} robots, seed {}, {} mode", episode_,
                 sim_->scene().name, sim_->scene().explorable_area_m2, rules_.horizon, sim_->robot_count(),
                 config_.seed, args_.mode);
  }

  /// Steps until the horizon, the planner's end, or a stop; returns how it ended.
  referee::Outcome run_episode() {
    auto next_tick = Clock::now();
    for (;;) {
      if (dds::stop_requested()) return {referee::Ending::kStopped, referee::kStoppedReason};
      handle_fleet_requests();
      handle_roster();
      const bool last = rules_.last_step(step_);
      guarded_step("observing", [&] { publish_observations(last); });
      barrier_->observations_published(step_, last, Clock::now());
      if (realtime_) {
        next_tick += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / args_.rate_hz));
        if (Clock::now() > next_tick) ++missed_;
        while (Clock::now() < next_tick && !dds::stop_requested()) {
          drain_inputs();
          std::this_thread::sleep_for(1ms);
        }
        drain_inputs();
        publish_status(false, "");
      } else {
        wait_lockstep();
      }
      if (const referee::Outcome outcome = rules_.judge(step_, barrier_->planner_report()); outcome.over())
        return outcome;
      guarded_step("stepping", [&] { sim_->step(barrier_->actions()); });
      ++step_;
    }
  }

  void announce(const RobotId& id) {
    msg::RobotInfo info;
    info.robot_id(id.str());
    info.source("sim");
    info.body().radius_m(config_.robot.radius_m);
    info.body().height_m(config_.robot.height_m);
    info.camera(camera_msg(config_.camera.mount_height_m));
    info.state(msg::ROBOT_ACTIVE);
    robots_w_->write(info);
  }

  msg::CameraIntrinsics camera_msg(double mount_height_m) const {
    const auto& c = sim_->camera();
    msg::CameraIntrinsics k;
    k.width(static_cast<std::uint16_t>(c.width));
    k.height(static_cast<std::uint16_t>(c.height));
    k.fx(c.fx), k.fy(c.fy), k.cx(c.cx), k.cy(c.cy);
    k.max_range_m(c.max_range_m);
    k.mount_height_m(mount_height_m);
    return k;
  }

  bool wait_for_services() {
    // Lockstep needs a mapping service and a planner before the first step.
    // They are known by what only they write (map/updates; plan/status):
    // other readers of sim/clock (a recorder, a viewer) must not pass for
    // them. (Not control/actions: the planner makes a robot's writer of it,
    // in the robot's partition, with the robot's first action.) Whether
    // their readers have matched the simulator's writers yet does not
    // matter: the lockstep topics are transient local, so the first step
    // reaches them when they do.
    const auto deadline = Clock::now() + std::chrono::duration<double>(args_.wait_services_s);
    bool logged = false;
    auto ready = [&] {
      return map_->matched_writers() >= 1 && status_r_->matched_writers() >= 1;
    };
    while (!ready()) {
      if (dds::stop_requested()) return false;
      if (Clock::now() > deadline) {
        spdlog::error("no mapping or planning service on domain {} after {:.0f} s (mapping services seen: {}, "
                      "planners: {})",
                      args_.node.domain, args_.wait_services_s, map_->matched_writers(), status_r_->matched_writers());
        return false;
      }
      if (!logged) spdlog::info("waiting for the mapping and planning services on domain {}", args_.node.domain);
      logged = true;
      health_.report(episode_, 0, "waiting", rejected_.count(), "waiting for mapping and planner");
      std::this_thread::sleep_for(20ms);
    }
    return true;
  }

  /// A request that is malformed or cannot be granted is answered with the
  /// reason (when its request id can be echoed) and counted.
  void handle_fleet_requests() {
    auto answer = [&](const std::string& request_id, const std::string& robot_id, const Result<void>& ok) {
      if (request_id.size() > dds::kMaxTextLength) return;  // the asker cannot be told: it is counted
      msg::FleetReply reply;
      reply.request_id(request_id);
      reply.robot_id(robot_id);
      reply.ok(ok.ok());
      if (!ok) reply.error(ok.error().message);
      reply_w_->write(reply);
    };
    while (auto s = spawn_r_->take_sample()) {
      if (!s->data) continue;
      const msg::SpawnRequest& r = *s->data;
      if (auto bad = dds::check(r)) {
        rejected_.reject(*bad, dds::sender_of(s->info));
        answer(r.request_id(), "", make_error(ErrorCode::kInvalidArgument, bad->message));
        continue;
      }
      sim::SpawnRequest req;
      if (!r.robot_id().empty()) req.id = RobotId(r.robot_id());
      if (!r.near_robot_id().empty()) req.near = RobotId(r.near_robot_id());
      if (r.has_pose()) req.pose = Pose2(r.pose().x(), r.pose().y(), r.pose().theta());
      Result<RobotId> id = guarded<RobotId>("fleet/spawn", [&] { return sim_->add_robot(req); });
      if (id) {
        barrier_->robot_joined(*id);
        answer(r.request_id(), id->str(), {});
        announce(*id);
        spdlog::info("step {}: robot '{}' joined", step_, id->str());
      } else {
        rejected_.reject(dds::reason::kRefused, "fleet/spawn '" + r.request_id() + "': " + id.error().message,
                         dds::sender_of(s->info));
        answer(r.request_id(), r.robot_id(), id.error());
      }
    }
    while (auto s = remove_r_->take_sample()) {
      if (!s->data) continue;
      const msg::RemoveRequest& r = *s->data;
      if (auto bad = dds::check(r)) {
        rejected_.reject(*bad, dds::sender_of(s->info));
        answer(r.request_id(), "", make_error(ErrorCode::kInvalidArgument, bad->message));
        continue;
      }
      const RobotId id(r.robot_id());
      auto ok = external_.count(id) ? Result<void>(make_error(ErrorCode::kFailedPrecondition,
                                                              "robot '" + id.str() +
                                                                  "' is announced by its own process; stop that "
                                                                  "process to remove it"))
                                    : guarded<void>("fleet/remove", [&] { return sim_->remove_robot(id); });
      if (ok) {
        msg::RobotInfo info;
        info.robot_id(id.str());
        robots_w_->dispose(info);
        barrier_->robot_left(id);
        spdlog::info("step {}: robot '{}' left", step_, id.str());
      } else {
        rejected_.reject(dds::reason::kRefused, "fleet/remove '" + r.request_id() + "': " + ok.error().message,
                         dds::sender_of(s->info));
      }
      answer(r.request_id(), id.str(), ok);
    }
  }

  /// A step's work that threw is reported and the episode goes on: the
  /// services wait out the step (lockstep) or take the next one.
  template <class F>
  void guarded_step(const char* what, F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      rejected_.reject(dds::reason::kFailed, "step " + std::to_string(step_) + ": " + what + " failed: " + e.what());
      health_.update_rejected(rejected_.count());
    }
  }

  /// `f()`, with whatever a library throws for this one request turned into
  /// its error: one request must not end the simulator.
  template <class T, class F>
  Result<T> guarded(const char* what, F&& f) {
    try {
      return f();
    } catch (const std::exception& e) {
      return make_error(ErrorCode::kInternal, std::string(what) + " failed: " + e.what());
    }
  }

  /// Robots announced on fleet/robots by processes of their own (comap-robot,
  /// or a real platform's bridge) get a simulated body while their instance
  /// lives: a disposal is a robot that left, a lapsed liveliness one that was
  /// lost (its process died). The simulator's own announcements are skipped.
  void handle_roster() {
    for (const auto& e : roster_.poll(&rejected_)) {
      if (e.info.source() == "sim") continue;
      using Kind = dds::FleetRoster::Event::Kind;
      msg::FleetReply reply;  // the robot's process learns whether it was taken, and why not
      reply.request_id(dds::roster_request_id(e.id));
      reply.robot_id(e.id.str());
      if (e.kind == Kind::kClaimed) {
        reply.ok(false);
        reply.error("robot '" + e.id.str() + "' is already in the fleet");
        reply_w_->write(reply);
      } else if (e.kind == Kind::kJoined) {
        sim::SpawnRequest req;
        req.id = e.id;
        auto id = guarded<RobotId>("fleet/robots", [&] { return sim_->add_robot(req); });
        reply.ok(id.ok());
        if (id) {
          barrier_->robot_joined(e.id);
          external_.insert(e.id);
          spdlog::info("step {}: robot '{}' joined, announced by its own process (source '{}')", step_, e.id.str(),
                       e.info.source());
        } else {
          reply.error(id.error().message);
          rejected_.reject(dds::reason::kRefused, "fleet/robots '" + e.id.str() + "': " + id.error().message);
        }
        reply_w_->write(reply);
      } else if (external_.erase(e.id)) {
        (void)sim_->remove_robot(e.id);
        barrier_->robot_left(e.id);
        spdlog::info("step {}: robot '{}' {}", step_, e.id.str(),
                     e.kind == Kind::kLeft ? "left" : "lost: the liveliness of its process lapsed");
      }
    }
  }

  /// The frames, then the tick, then the poses: the mapping service starts
  /// on the tick, and the planner needs the poses only once the map is in.
  void publish_observations(bool last) {
    msg::SimTick tick;
    tick.episode(episode_);
    tick.step(static_cast<std::uint32_t>(step_));
    tick.last(last);
    const std::vector<sim::Observation> observations = sim_->observe();
    for (const auto& o : observations) {
      msg::DepthFrame frame;
      frame.robot_id(o.id.str());
      frame.episode(episode_);
      frame.step(static_cast<std::uint32_t>(step_));
      frame.pose(dds::to_msg(o.pose));
      frame.intrinsics(camera_msg(o.camera.height_m));
      frame.depth_mm(dds::depth_to_msg(o.depth));
      depth_w_->write(frame);
      tick.robots_alive().push_back(o.id.str());
    }
    clock_w_->write(tick);
    for (const auto& o : observations) {
      msg::RobotPose pose;
      pose.robot_id(o.id.str());
      pose.episode(episode_);
      pose.step(static_cast<std::uint32_t>(step_));
      pose.pose(dds::to_msg(o.pose));
      pose.bumped(o.bumped);
      pose_w_->write(pose);
    }
  }

  /// Takes whatever came in: actions, the planner's status, map patches.
  /// Only the planner followed (planner_) is heard; what it says goes to the
  /// referee's barrier, which takes only answers about the episode and the
  /// step in play.
  void drain_inputs() {
    while (auto s = dds::take_checked_sample(*actions_r_, rejected_)) {
      const msg::ActionCommand& a = *s->data;
      const std::string what = "control/actions for '" + a.robot_id() + "' step " + std::to_string(a.step());
      if (!planner_.admit(s->info, rejected_, what)) continue;
      const Action action = *dds::from_msg(a.action(), what);  // checked on the way in
      count_refusal(barrier_->action(a.episode(), RobotId(a.robot_id()), static_cast<int>(a.step()), action), what,
                    s->info);
    }
    while (auto s = dds::take_checked_sample(*status_r_, rejected_)) {
      const msg::PlannerStatus& st = *s->data;
      const std::string what = "plan/status step " + std::to_string(st.step());
      if (!planner_.admit(s->info, rejected_, what)) continue;
      count_refusal(barrier_->planner_status(st.episode(), static_cast<int>(st.step()), {st.done(), st.reason()}),
                    what, s->info);
    }
    map_->poll(rejected_);
    barrier_->map_received(map_->replica().step());
  }

  /// A late answer to an episode that is over is no fault; the rest of what
  /// the barrier refuses is counted under the sender.
  void count_refusal(const referee::Verdict& v, const std::string& what, const eprosima::fastdds::dds::SampleInfo& info) {
    using referee::Admission;
    if (v.taken() || v.admission == Admission::kPastEpisode) return;
    const char* reason = v.admission == Admission::kStale          ? dds::reason::kStale
                         : v.admission == Admission::kUnknownRobot ? dds::reason::kUnknownRobot
                                                                   : dds::reason::kFuture;
    rejected_.reject(reason, what + ": " + v.why, dds::sender_of(info));
  }

  void wait_lockstep() {
    map_->expect(step_);
    bool published = false;
    for (;;) {
      drain_inputs();
      // The step's coverage is known once its map is in: computed and sent
      // while the planner decides, not after it (in process it is one more
      // thing done in turn, here it is off the step's critical path).
      if (!published && barrier_->map_in()) {
        publish_status(false, "");
        published = true;
      }
      barrier_->time_now(Clock::now());
      if (barrier_->may_proceed() || dds::stop_requested()) break;
      waiter_->wait(5ms);
    }
    if (barrier_->phase() == referee::StepBarrier::Phase::kTimedOut) {
      ++timeouts_;
      std::string stopping;
      for (const RobotId& id : barrier_->without_action()) stopping += (stopping.empty() ? "" : ", ") + id.str();
      spdlog::warn("step {}: no {} after {:.1f} s; robots without an action stop ({})", step_,
                   barrier_->missing() == referee::StepBarrier::Missing::kMap ? "map" : "planner answer",
                   args_.lockstep_timeout_s, stopping.empty() ? "none" : stopping);
    }
    if (!published) publish_status(false, "");
  }

  void publish_status(bool done, const std::string& reason) {
    const auto cov = referee::coverage(map_->replica().map(), sim_->scene());
    msg::EpisodeStatus s;
    s.episode(episode_);
    s.scene(sim_->scene().name);
    s.map_frame(dds::to_msg(map_->replica().map().geometry()));
    s.scene_area_m2(sim_->scene().explorable_area_m2);
    s.max_steps(static_cast<std::uint32_t>(rules_.horizon));
    s.step(static_cast<std::uint32_t>(step_));
    s.explored_m2(cov.covered_m2);
    s.coverage_pct(cov.percent);
    s.done(done);
    s.reason(reason);
    episode_w_->write(s);
    char detail[160];
    std::snprintf(detail, sizeof detail, "%zu robots, coverage %.1f %%, %d timeouts, %d missed ticks",
                  sim_->robot_count(), cov.percent, timeouts_, missed_);
    health_.report(episode_, static_cast<std::uint32_t>(step_), done ? "done" : "running", rejected_.count(),
                   detail);
  }

  int finish(const std::string& reason) {
    publish_status(true, reason);
    spdlog::info("episode over at step {}: {}", step_, reason);
    // Stay up (answering nothing new) until told to stop, so that late
    // readers get the final state; let reliable readers have it first.
    episode_w_->wait_for_acknowledgments(2000ms);
    while (!dds::stop_requested()) {
      handle_fleet_requests_after_end();
      drain_inputs();  // late actions and map patches: refused ones are still counted
      health_.update_rejected(rejected_.count());
      std::this_thread::sleep_for(20ms);
    }
    return 0;
  }

  void handle_fleet_requests_after_end() {
    auto refuse = [&](const std::string& request_id) {
      msg::FleetReply reply;
      reply.request_id(request_id);
      reply.ok(false);
      reply.error("the episode is over");
      reply_w_->write(reply);
    };
    while (auto r = spawn_r_->take()) refuse(r->request_id());
    while (auto r = remove_r_->take()) refuse(r->request_id());
  }

  SimArgs args_;
  Config config_;
  dds::Participant participant_;
  dds::Health health_;
  dds::Rejections rejected_;
  bool realtime_;
  std::unique_ptr<dds::Writer<msg::RobotInfoPubSubType>> robots_w_;
  std::unique_ptr<dds::Writer<msg::RobotPosePubSubType>> pose_w_;
  std::unique_ptr<dds::Writer<msg::DepthFramePubSubType>> depth_w_;
  std::unique_ptr<dds::Writer<msg::SimTickPubSubType>> clock_w_;
  std::unique_ptr<dds::Writer<msg::EpisodeStatusPubSubType>> episode_w_;
  std::unique_ptr<dds::Writer<msg::FleetReplyPubSubType>> reply_w_;
  std::unique_ptr<dds::Reader<msg::SpawnRequestPubSubType>> spawn_r_;
  std::unique_ptr<dds::Reader<msg::RemoveRequestPubSubType>> remove_r_;
  std::unique_ptr<dds::Reader<msg::ActionCommandPubSubType>> actions_r_;
  std::unique_ptr<dds::Reader<msg::PlannerStatusPubSubType>> status_r_;
  std::optional<sim::FleetSim> sim_;
  std::optional<dds::MapFollower> map_;
  std::optional<dds::Waiter> waiter_;  // planner status, map
  referee::EpisodeSeries series_;
  referee::EpisodeRules rules_;
  std::optional<referee::StepBarrier> barrier_;  // the episode's; its fleet is sim_'s
  std::uint32_t episode_{0};
  dds::FleetRoster roster_{participant_};
  dds::Authority planner_{participant_, "planner"};  // whose actions and status are heard
  std::set<RobotId> external_;  // robots whose own process announces them
  int step_{0};
  int timeouts_{0};
  int missed_{0};
};

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  comap::SimArgs args;
  CLI::App app{"comap-sim: the fleet simulator as a DDS service"};
  // Every option's default in --help; set before the options are added.
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", comap::version_line("comap-sim"));
  args.node.add_to(app);
  app.add_option("--scene", args.scene,
                 "NAME[:SEED] (NAME: " + CLI::detail::join(comap::sim::scene_preset_names(), ", ") + ") or PATH.yaml");
  app.add_option("--seed", args.seed, "seed for spawns and noise (the config's seed)")
      ->check(comap::dds::seed_validator());
  app.add_option("--robots", args.robots, "robots at the start (-1: the config's episode.robots)")
      ->check(CLI::Range(0, 256));
  app.add_option("--max-steps", args.max_steps, "horizon (0: the paper's, 5000 or 10000 steps)")
      ->check(comap::dds::integer_at_least(0));
  app.add_option("--mode", args.mode, "lockstep or realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--rate-hz", args.rate_hz, "steps per second in real time (iGibson: 5)")
      ->check(comap::dds::finite_number())
      ->check(CLI::Range(0.1, 1000.0));
  app.add_option("--lockstep-timeout", args.lockstep_timeout_s, "seconds to wait for the map and the actions of a step")
      ->check(comap::dds::finite_number())
      ->check(CLI::Range(0.01, 3600.0));
  app.add_option("--wait-services", args.wait_services_s, "seconds to wait for the mapping and planning services")
      ->check(comap::dds::finite_number())
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--episode", args.episode, "episode number carried in every message (of the first episode)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{UINT32_MAX}));  // strtoull would wrap a negative number
  app.add_option("--episodes", args.episodes,
                 "episodes one after another, the k-th with seed + k (0: until stopped)")
      ->check(comap::dds::integer_at_least(0));
  CLI11_PARSE(app, argc, argv);
  return comap::dds::run_node(
      "comap-sim", args.node,
      [&](const comap::Config& config) {
        comap::SimService service(args, config);
        return service.run();
      },
      [&](comap::Config& config) {  // --seed when given, else the config's
        if (app.get_option("--seed")->count()) config.seed = args.seed;
      });
}
