#pragma once
// Topic names and their QoS (DESIGN.md section 4; docs/topics.md). Types
// live in idl/comap/msg/. Writers and readers of a topic take their QoS from
// here, so that they always match.

#include <map>
#include <memory>
#include <set>
#include <string>

#include "comap/dds/participant.hpp"

namespace comap::dds::topics {

inline constexpr const char* kRobots = "fleet/robots";
inline constexpr const char* kSpawn = "fleet/spawn";
inline constexpr const char* kRemove = "fleet/remove";
inline constexpr const char* kFleetReply = "fleet/reply";
inline constexpr const char* kDepth = "sensor/depth";
inline constexpr const char* kPose = "state/pose";
inline constexpr const char* kMapUpdates = "map/updates";
inline constexpr const char* kMapSnapshot = "map/snapshot";
inline constexpr const char* kMapResync = "map/resync";
inline constexpr const char* kGoals = "plan/goals";
inline constexpr const char* kActions = "control/actions";
inline constexpr const char* kPlannerStatus = "plan/status";
inline constexpr const char* kClock = "sim/clock";
inline constexpr const char* kEpisode = "sim/episode";
inline constexpr const char* kPolicy = "train/policy";
inline constexpr const char* kRound = "train/round";
inline constexpr const char* kExperience = "train/experience";
inline constexpr const char* kWorkers = "train/workers";
inline constexpr const char* kTrainingStatus = "train/status";
inline constexpr const char* kHealth = "services/health";

/// plan/goals and control/actions are per robot: each robot's samples go
/// in a partition of its own, "robot/ID", where a writer of that partition
/// puts them, so that DDS Security can grant a robot its own goals and
/// actions and no other robot's (deploy/security/make-fleet-security). A
/// reader of every robot's (the simulator, the recorder) takes kEveryRobot.
inline constexpr const char* kEveryRobot = "robot/*";
inline std::string robot_partition(const std::string& robot_id) { return "robot/" + robot_id; }
/// `qos` in `partition`.
inline EndpointQos in(EndpointQos qos, std::string partition) {
  qos.partition = std::move(partition);
  return qos;
}

/// The writer of a per-robot topic: one DDS writer a robot, in its
/// partition, made with the robot's first sample (sample.robot_id() picks
/// it, so a sample cannot land in another robot's partition).
template <class PubSub>
class RobotWriters final {
 public:
  using Message = typename PubSub::type;
  RobotWriters(Participant& participant, std::string topic, EndpointQos qos)
      : participant_(participant), topic_(std::move(topic)), qos_(std::move(qos)) {}
  bool write(const Message& m) {
    auto& w = writers_[m.robot_id()];
    if (!w) w = std::make_unique<Writer<PubSub>>(participant_, topic_, in(qos_, robot_partition(m.robot_id())));
    return w->write(m);
  }
  /// Drops the writers of robots not in `robots` (robots that left).
  void keep_only(const std::set<std::string>& robots) {
    std::erase_if(writers_, [&](const auto& w) { return !robots.count(w.first); });
  }

 private:
  Participant& participant_;
  std::string topic_;
  EndpointQos qos_;
  std::map<std::string, std::unique_ptr<Writer<PubSub>>> writers_;
};

/// fleet/robots and services/health: one instance per robot or service,
/// alive while its writer asserts liveliness (a crash is seen within 2 s).
inline EndpointQos presence() { return {Durability::kState, 1, false, 2.0, -1}; }
/// Requests and replies (fleet/spawn, fleet/remove, fleet/reply): reliable,
/// 64 samples per instance kept for slow readers.
inline EndpointQos stream() { return {Durability::kStream, 64}; }
/// The per-step handoffs of lockstep (sim/clock, control/actions,
/// plan/status): reliable and transient local, 64 samples kept. Transient
/// local because a volatile reader drops what was written between the
/// writer matching it and it matching the writer: at start-up that was a
/// lost tick 0 and a step that waited for its timeout. A late or restarted
/// reader gets the recent steps too; the services act on the newest.
inline EndpointQos steps() { return {Durability::kState, 64}; }
/// sensor/depth: best effort in real time (the next frame is worth more
/// than a resent one). In lockstep reliable and transient local, as steps(),
/// with the last 32 frames of each robot kept: more than the 25 steps
/// between map snapshots, so that a restarted mapping service rebuilds the
/// map from its last snapshot and these frames.
inline EndpointQos sensors(bool realtime) {
  return realtime ? EndpointQos{Durability::kStream, 64, true} : EndpointQos{Durability::kState, 32};
}
/// state/pose: as sensor/depth; poses are small: 512 kept per robot, so
/// that a recorder that falls behind for a second loses none.
inline EndpointQos poses(bool realtime) {
  return realtime ? EndpointQos{Durability::kStream, 512, true} : EndpointQos{Durability::kState, 512};
}
/// train/policy: the current policy, about a megabyte. Reliable and
/// transient local, keep last 1: a planner that starts or restarts later
/// gets the newest policy at once, while its publisher lives.
inline EndpointQos policy() { return {Durability::kState, 1}; }
/// train/round and train/status: the learner's current round and state, the
/// newest only, for late joiners too.
inline EndpointQos training_round() { return {Durability::kState, 1}; }
/// train/experience: one episode a sample, tens of kilobytes to a megabyte;
/// reliable and volatile (a round's episodes are of no use to a learner that
/// starts later: it issues its round anew). 64 kept: a worker sends a
/// handful a round, and the learner takes them as they come.
inline EndpointQos experience() { return {Durability::kStream, 64}; }
/// sim/episode and plan/goals: per-step state that late joiners read too.
inline EndpointQos state_stream() { return {Durability::kState, 512}; }
/// map/updates and map/snapshot: exclusive ownership, so that readers follow
/// the strongest live mapping service, with a 1 s liveliness lease, so that
/// a hot standby takes over a second after the primary dies. Readers pass
/// any strength.
inline EndpointQos map_updates(int strength = 0) { return {Durability::kStream, 64, false, 1.0, strength}; }
inline EndpointQos map_snapshot(int strength = 0) { return {Durability::kState, 1, false, 1.0, strength}; }

}  // namespace comap::dds::topics
