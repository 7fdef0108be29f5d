// comap-mapping: the mapping service. Fuses sensor/depth into one occupancy
// map and publishes what changed at each step on map/updates, and the whole
// map every --snapshot-every steps on map/snapshot (transient local: a late
// or restarted planner starts from it).
//
// Per step it integrates the frames of the robots sim/clock lists, in that
// order, once all have come (lockstep), or whatever has come when the next
// tick arrives (real time). Frames that are malformed (a NaN pose, a depth
// size that does not match the intrinsics, an unknown robot) are refused,
// counted and logged.
//
// Restart: with --state FILE the service saves its map with every snapshot;
// started again with the same file it picks up from there, and integrates
// the later steps from the frames the simulator keeps (transient local, the
// last 32 steps in lockstep), so the map is the one that was lost. In real
// time frames are not kept: --state-every 1 saves it at every step.
//
// Hot standby: run a second instance with --strength lower than the
// primary's. Both integrate every frame; readers follow the strongest live
// writer (exclusive ownership), so when the primary dies the standby's
// updates and snapshots take over with nothing lost.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "comap/core/map_codec.hpp"
#include "comap/core/version.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/topics.hpp"
#include "comap/mapping/mapper.hpp"
#include "comap/mapping/state_file.hpp"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"

using namespace std::chrono_literals;

namespace comap {
namespace {

struct MappingArgs {
  dds::NodeArgs node;
  int snapshot_every{25};
  int strength{100};
  bool best_effort{false};
  std::string name{"mapping"};
  std::string state_file;  // empty: none
  int state_every{0};      // steps between state writes; 0: with every snapshot
};

class MappingService {
 public:
  MappingService(const MappingArgs& args, const Config& config)
      : args_(args),
        config_(config),
        participant_(args.node.domain, "comap-" + args.name, args.node.profile),
        health_(participant_, args.name, "mapping", args.node.health_every, &rejected_) {
    namespace t = dds::topics;
    patch_w_ = std::make_unique<dds::Writer<msg::MapPatchPubSubType>>(participant_, t::kMapUpdates,
                                                                      t::map_updates(args.strength));
    snapshot_w_ = std::make_unique<dds::Writer<msg::MapSnapshotPubSubType>>(participant_, t::kMapSnapshot,
                                                                            t::map_snapshot(args.strength));
    depth_r_ = std::make_unique<dds::Reader<msg::DepthFramePubSubType>>(participant_, t::kDepth,
                                                                        t::sensors(args.best_effort));
    clock_r_ = std::make_unique<dds::Reader<msg::SimTickPubSubType>>(participant_, t::kClock, t::steps());
    episode_r_ = std::make_unique<dds::Reader<msg::EpisodeStatusPubSubType>>(participant_, t::kEpisode,
                                                                             t::state_stream());
    resync_r_ = std::make_unique<dds::Reader<msg::MapResyncRequestPubSubType>>(participant_, t::kMapResync,
                                                                               t::stream());
    // The simulator sends a step's frames, then its tick: the tick wakes the
    // service (the frames are in by then; the 5 ms timeout of the wait
    // covers any other order).
    waiter_.add(*clock_r_);
    waiter_.add(*resync_r_);
  }

  int run() {
    while (!dds::stop_requested()) {
      take_episode();
      if (!mapper_) {
        health_.report(0, 0, "waiting", rejected_.count(), "waiting for an episode on sim/episode");
        episode_r_->wait(20ms);
        continue;
      }
      take_frames();
      answer_resync_requests();
      take_ticks();
      // A step's missing frames are not coming once a frame of a later step
      // came: the simulator's one writer sends them in order. (A later tick
      // alone proves nothing: replayed history comes topic by topic.)
      while (!ticks_.empty() && integrate_guarded(ticks_.front()))
        ticks_.erase(ticks_.begin());
      health_.update_rejected(rejected_.count() + mapper_->rejections().frames_rejected());
      waiter_.wait(5ms);
    }
    return 0;
  }

 private:
  /// A new episode (or the first one seen) sets the map's frame and starts an empty map.
  void take_episode() {
    while (auto s = dds::take_checked_sample(*episode_r_, rejected_)) {
      const auto& e = s->data;
      if (!sim_.admit(s->info, rejected_, "sim/episode " + std::to_string(e->episode()))) continue;
      if (mapper_ && e->episode() <= episode_) continue;  // the current episode's, or an older one's
      auto g = dds::from_msg(e->map_frame(), "sim/episode " + std::to_string(e->episode()));
      if (!g) {
        rejected_.reject(dds::reason::kOutOfRange, g.error().message, dds::sender_of(s->info));
        continue;
      }
      mapper_.emplace(*g, config_.mapping, config_.robot);
      episode_ = e->episode();
      robots_.clear();
      pending_.erase(pending_.begin(), pending_.lower_bound({episode_, 0}));  // a newer episode's frames stay
      std::erase_if(ticks_, [&](const msg::SimTick& t) { return t.episode() < episode_; });
      last_step_ = -1;
      version_ = 0;
      spdlog::info("episode {} on {}: a {} x {} map at {} m", episode_, e->scene(), g->width, g->height, g->resolution);
      restore_state();
    }
  }

  void take_frames() {
    while (auto s = dds::take_checked_sample(*depth_r_, rejected_)) {
      auto& f = s->data;
      const std::string what = "sensor/depth from '" + f->robot_id() + "' step " + std::to_string(f->step());
      if (!sim_.admit(s->info, rejected_, what)) continue;
      // checked: the id, the pose and the size are good
      const RobotId id(f->robot_id());
      auto pose = dds::from_msg(f->pose(), what);
      auto depth = dds::depth_from_msg(*f);
      const auto& k = f->intrinsics();
      if (f->episode() < episode_) continue;  // an episode that is over
      // a step already integrated: history replayed to a restarted service
      if (static_cast<int>(f->step()) <= last_step_ && f->episode() == episode_) continue;
      mapping::DepthFrame frame{id, static_cast<int>(f->step()), *pose, k.mount_height_m(),
                                {k.width(), k.height(), k.fx(), k.fy(), k.cx(), k.cy()}, std::move(*depth)};
      const StepKey key{f->episode(), f->step()};
      newest_frame_ = std::max(newest_frame_, key);
      pending_[key].push_back(std::move(frame));
    }
  }

  void take_ticks() {
    while (auto s = dds::take_checked_sample(*clock_r_, rejected_))
      if (sim_.admit(s->info, rejected_, "sim/clock step " + std::to_string(s->data->step())))
        ticks_.push_back(std::move(*s->data));
  }

  /// try_integrate, with what a library throws for this step reported and
  /// the step given up: one step must not end the service.
  bool integrate_guarded(const msg::SimTick& tick) {
    try {
      return try_integrate(tick, StepKey{tick.episode(), tick.step()} < newest_frame_);
    } catch (const std::exception& e) {
      rejected_.reject(dds::reason::kFailed, "step " + std::to_string(tick.step()) + ": integrating failed: " + e.what());
      return true;
    }
  }

  /// A restarted service picks up from its state file, if it is of this
  /// episode: the later steps' frames come from the simulator's history.
  void restore_state() {
    if (args_.state_file.empty() || !std::filesystem::exists(args_.state_file)) return;
    auto state = mapping::load_state(args_.state_file);
    if (!state) {
      // Kept aside, not overwritten: it may be worth a look.
      const std::string aside = args_.state_file + ".unreadable";
      std::filesystem::rename(args_.state_file, aside);
      spdlog::error("{}; moved to '{}', starting from an empty map", state.error().message, aside);
      return;
    }
    if (state->episode != episode_) {
      spdlog::info("the state in '{}' is of episode {}, not {}: starting from an empty map", args_.state_file,
                   state->episode, episode_);
      return;
    }
    if (auto ok = mapper_->restore(state->static_map, state->robots); !ok) {
      spdlog::error("mapping state '{}': {}; starting from an empty map", args_.state_file, ok.error().message);
      return;
    }
    for (const auto& [id, pose] : state->robots) robots_.insert(id);
    last_step_ = state->step;
    version_ = state->version;
    spdlog::info("restored the map of step {} (version {}, {} robots) from '{}'", last_step_, version_,
                 robots_.size(), args_.state_file);
  }

  void save_state() {
    if (args_.state_file.empty()) return;
    mapping::MapperState s{episode_, last_step_, version_, mapper_->static_map(), mapper_->robots()};
    if (auto ok = mapping::save_state(args_.state_file, s); !ok) spdlog::warn("{}", ok.error().message);
  }

  /// A reader that missed a patch asked for the whole map: send it now.
  void answer_resync_requests() {
    bool asked = false;
    while (auto r = dds::take_checked(*resync_r_, rejected_)) asked = true;
    if (asked && last_step_ >= 0) publish_snapshot();
  }

  void publish_snapshot() {
    MapSnapshot s = encode_snapshot(mapper_->map());
    s.step = last_step_;
    s.version = version_;
    snapshot_w_->write(dds::to_msg(s, episode_));
  }

  /// Integrates the step of `tick` if all its frames are in (or `force`:
  /// the missing ones are not coming). False: wait.
  bool try_integrate(const msg::SimTick& tick, bool force) {
    if (tick.episode() > episode_) return false;  // its sim/episode sample is on the way
    if (tick.episode() < episode_ || static_cast<int>(tick.step()) <= last_step_) return true;  // over, or a repeat
    auto& frames = pending_[{tick.episode(), tick.step()}];
    std::set<RobotId> alive;
    for (const std::string& name : tick.robots_alive()) alive.emplace(name);
    auto frame_of = [&](const RobotId& id) {
      return std::find_if(frames.begin(), frames.end(), [&](const auto& f) { return f.robot == id; });
    };
    std::size_t in = 0;
    for (const RobotId& id : alive) in += frame_of(id) != frames.end();
    if (in < alive.size() && !force) {  // wait for the rest
      spdlog::debug("step {}: {} of {} frames in; waiting", tick.step(), in, alive.size());
      return false;
    }
    for (const auto& f : frames)
      if (!alive.count(f.robot))
        rejected_.reject(dds::reason::kUnknownRobot, "sensor/depth from '" + f.robot.str() +
                                                         "': not in the fleet at step " + std::to_string(tick.step()));
    std::vector<mapping::DepthFrame> ordered;  // in the tick's order: the simulator's
    for (const std::string& name : tick.robots_alive())
      if (auto it = frame_of(RobotId(name)); it != frames.end()) ordered.push_back(std::move(*it));
    // The fleet of this step: newcomers join at their frame's pose, the departed leave.
    for (auto it = robots_.begin(); it != robots_.end();) {
      if (!alive.count(*it)) {
        (void)mapper_->remove_robot(*it);
        it = robots_.erase(it);
      } else {
        ++it;
      }
    }
    for (const auto& f : ordered)
      if (!robots_.count(f.robot)) {
        if (auto ok = mapper_->add_robot(f.robot, f.pose); ok) robots_.insert(f.robot);
        else rejected_.reject(dds::reason::kFailed, ok.error().message);
      }
    const int integrated = mapper_->integrate_all(ordered);
    spdlog::debug("step {}: integrated {} of {} frames{}", tick.step(), integrated, alive.size(), force ? " (forced)" : "");
    episode_ = tick.episode();
    last_step_ = static_cast<int>(tick.step());
    pending_.erase(pending_.begin(), pending_.upper_bound({episode_, tick.step()}));

    MapPatch patch = encode_patch(mapper_->map(), mapper_->take_changed_tiles(), mapper_->tile_size());
    patch.step = last_step_;
    patch.version = ++version_;
    const bool snapshot = last_step_ % args_.snapshot_every == 0 || tick.last();
    // Saved before the patch goes out: a service killed in between then
    // restores at least what its readers hold, and their map never shrinks.
    if (snapshot || (args_.state_every > 0 && last_step_ % args_.state_every == 0)) save_state();
    patch_w_->write(dds::to_msg(patch, episode_));
    if (snapshot) publish_snapshot();
    char detail[120];
    std::snprintf(detail, sizeof detail, "%d of %zu frames integrated, map version %u", integrated,
                  tick.robots_alive().size(), version_);
    health_.report(episode_, static_cast<std::uint32_t>(last_step_), "running",
                   rejected_.count() + mapper_->rejections().frames_rejected(), detail);
    return true;
  }

  MappingArgs args_;
  Config config_;
  dds::Participant participant_;
  std::optional<mapping::Mapper> mapper_;
  dds::Health health_;
  dds::Rejections rejected_;
  dds::Authority sim_{participant_, "simulator"};  // whose episode, clock and frames are heard
  std::unique_ptr<dds::Writer<msg::MapPatchPubSubType>> patch_w_;
  std::unique_ptr<dds::Writer<msg::MapSnapshotPubSubType>> snapshot_w_;
  std::unique_ptr<dds::Reader<msg::DepthFramePubSubType>> depth_r_;
  std::unique_ptr<dds::Reader<msg::SimTickPubSubType>> clock_r_;
  std::unique_ptr<dds::Reader<msg::EpisodeStatusPubSubType>> episode_r_;
  std::unique_ptr<dds::Reader<msg::MapResyncRequestPubSubType>> resync_r_;
  dds::Waiter waiter_;  // ticks, resync requests
  std::vector<msg::SimTick> ticks_;
  using StepKey = std::pair<std::uint32_t, std::uint32_t>;  // episode, step
  std::map<StepKey, std::vector<mapping::DepthFrame>> pending_;
  std::set<RobotId> robots_;
  std::uint32_t episode_{0};
  std::uint32_t version_{0};
  int last_step_{-1};
  StepKey newest_frame_{0, 0};  // of the frames seen
};

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  comap::MappingArgs args;
  CLI::App app{"comap-mapping: the mapping service (depth frames in, map updates and snapshots out)"};
  // Every option's default in --help; set before the options are added.
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", comap::version_line("comap-mapping"));
  args.node.add_to(app);
  app.add_option("--snapshot-every", args.snapshot_every, "steps between map snapshots")
      ->check(comap::dds::integer_at_least(1));
  app.add_option("--strength", args.strength, "ownership strength: the strongest live mapping service is followed")
      ->check(comap::dds::integer_at_least(0));
  app.add_flag("--best-effort", args.best_effort, "take sensor/depth best effort (for a simulator in real-time mode)");
  app.add_option("--name", args.name, "instance name on services/health (e.g. mapping-standby)");
  app.add_option("--state", args.state_file,
                 "state file, written with every snapshot; a restarted service picks up from it");
  app.add_option("--state-every", args.state_every,
                 "steps between writes of the state file (0: with every snapshot); in real time the frames of "
                 "the steps since are not kept, so 1 loses nothing")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  return comap::dds::run_node("comap-" + args.name, args.node, [&](const comap::Config& config) {
    comap::MappingService service(args, config);
    return service.run();
  });
}
