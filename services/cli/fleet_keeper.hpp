#pragma once
// The robots a simulator spawned on request (`comap robot add`) live in its
// process: a restarted simulator has only its initial robots and those that
// processes of their own announce. The keeper, run by `comap up`, remembers
// the simulator's robots and asks a restarted simulator to spawn them again.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "comap/core/ids.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/roster.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"

namespace comap::cli {

class FleetKeeper final {
 public:
  /// `initial`: the ids a new simulator gives its own robots (not asked for
  /// again). `log` gets one line per robot spawned again or refused.
  FleetKeeper(dds::Participant& participant, std::set<RobotId> initial, std::function<void(const std::string&)> log);

  /// Takes what came in (remembers the simulator's robots, takes its
  /// answers) and sends what is due. Call it often.
  void poll();
  /// The simulator is being restarted into `episode`: the robots it had are
  /// asked for from the new one once it steps in that episode (it takes
  /// requests only then: sent earlier they would pile up), again every two
  /// seconds until it answers (a request sent before the new simulator's
  /// reader matched is lost), for at most a minute.
  void simulator_restarted(std::uint32_t episode);

 private:
  dds::FleetRoster roster_;
  dds::Writer<msg::SpawnRequestPubSubType> spawn_;
  dds::Reader<msg::FleetReplyPubSubType> replies_;
  dds::Reader<msg::EpisodeStatusPubSubType> episodes_;
  std::uint32_t restarted_episode_{0};
  bool stepping_{false};  // the restarted simulator has stepped in restarted_episode_
  std::set<RobotId> initial_, known_;  // known_: joined on request, not removed since
  std::map<RobotId, std::string> pending_;  // robot -> request id
  std::chrono::steady_clock::time_point last_sent_, pending_since_;
  int round_{0};
  std::function<void(const std::string&)> log_;
};

}  // namespace comap::cli
