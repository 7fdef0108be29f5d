#include "fleet_keeper.hpp"

#include <unistd.h>

#include "comap/dds/topics.hpp"

namespace comap::cli {

namespace t = dds::topics;
using namespace std::chrono_literals;

FleetKeeper::FleetKeeper(dds::Participant& participant, std::set<RobotId> initial,
                         std::function<void(const std::string&)> log)
    : roster_(participant),
      spawn_(participant, t::kSpawn, t::stream()),
      replies_(participant, t::kFleetReply, t::stream()),
      episodes_(participant, t::kEpisode, t::state_stream()),
      initial_(std::move(initial)),
      log_(std::move(log)) {}

void FleetKeeper::poll() {
  using Kind = dds::FleetRoster::Event::Kind;
  for (const auto& e : roster_.poll()) {
    if (e.info.source() != "sim" || initial_.count(e.id)) continue;
    // A lost robot of the simulator's is one whose simulator died: it is
    // what a restarted one is asked for. A disposed one left on purpose.
    if (e.kind == Kind::kJoined) known_.insert(e.id);
    else if (e.kind == Kind::kLeft) known_.erase(e.id);
  }
  while (auto r = replies_.take()) {
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (r->request_id().rfind(it->second + ":", 0) != 0) continue;
      if (r->ok()) log_("robot '" + it->first.str() + "' is back: the restarted simulator spawned it again");
      else log_("robot '" + it->first.str() + "' was not spawned again: " + r->error());
      pending_.erase(it);
      break;
    }
  }
  while (auto e = episodes_.take())
    if (e->episode() >= restarted_episode_ && e->step() >= 1) stepping_ = true;
  if (pending_.empty()) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - pending_since_ > 60s) {
    for (const auto& [id, request] : pending_) log_("robot '" + id.str() + "' was not spawned again: no answer in 60 s");
    pending_.clear();
    return;
  }
  if (!stepping_ || now - last_sent_ < 2s) return;
  last_sent_ = now;
  ++round_;
  for (const auto& [id, request] : pending_) {
    msg::SpawnRequest r;
    r.request_id(request + ":" + std::to_string(round_));
    r.robot_id(id.str());
    spawn_.write(r);
  }
}

void FleetKeeper::simulator_restarted(std::uint32_t episode) {
  poll();
  restarted_episode_ = episode;
  stepping_ = false;
  for (const RobotId& id : known_)
    pending_.emplace(id, "comap-up-" + std::to_string(getpid()) + ":" + id.str());
  pending_since_ = std::chrono::steady_clock::now();
  last_sent_ = {};
}

}  // namespace comap::cli
