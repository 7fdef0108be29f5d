#pragma once
// What `comap up` starts a restarted simulator with. A simulator's world
// (bodies, physics) lives only in its process, so a restarted one cannot go
// on with the episode it was in: it starts the next one, seeded as that
// episode would have been. The robots it had spawned on request (`comap
// robot add`) lived in it too: the new one is asked for them again. Robots
// with processes of their own announce themselves to it unasked.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "comap/core/ids.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/roster.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "services.hpp"

namespace comap::cli {

class SimulatorRestarts final {
 public:
  /// `spec`: what the services were started with. `log` gets a line when a
  /// restart starts another episode, and one per robot spawned again or not.
  SimulatorRestarts(dds::Participant& participant, ServiceSpec spec, std::function<void(const std::string&)> log);

  /// Takes what came in (the episodes, the simulator's robots, its answers)
  /// and sends what is due. Call it often.
  void poll();
  /// The simulator's arguments, at each start: the first time as `spec`
  /// says; after that at the episode after the last one seen on
  /// sim/episode (or, if none was, the first one again). The robots it had
  /// spawned are asked for once it steps in that episode (it takes requests
  /// only then: sent earlier they would pile up), again every two seconds
  /// until it answers (a request sent before the new simulator's reader
  /// matched is lost), for at most a minute.
  std::vector<std::string> args();

 private:
  ServiceSpec spec_;
  std::function<void(const std::string&)> log_;
  dds::FleetRoster roster_;
  dds::Writer<msg::SpawnRequestPubSubType> spawn_;
  dds::Reader<msg::FleetReplyPubSubType> replies_;
  dds::Reader<msg::EpisodeStatusPubSubType> episodes_;
  bool started_{false};
  std::optional<std::uint32_t> episode_seen_;  // the newest on sim/episode
  std::uint32_t restarted_episode_{0};
  bool stepping_{false};  // the restarted simulator has stepped in restarted_episode_
  std::set<RobotId> initial_, known_;  // known_: joined on request, not removed since
  std::map<RobotId, std::string> pending_;  // robot -> request id
  std::chrono::steady_clock::time_point last_sent_, pending_since_;
  int round_{0};
};

}  // namespace comap::cli
