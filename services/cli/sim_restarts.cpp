#include "sim_restarts.hpp"

#include <unistd.h>

#include <algorithm>

#include "comap/dds/topics.hpp"
#include "comap/referee/rules.hpp"

namespace comap::cli {

namespace t = dds::topics;
using namespace std::chrono_literals;

SimulatorRestarts::SimulatorRestarts(dds::Participant& participant, ServiceSpec spec,
                                     std::function<void(const std::string&)> log)
    : spec_(std::move(spec)),
      log_(std::move(log)),
      roster_(participant),
      spawn_(participant, t::kSpawn, t::stream()),
      replies_(participant, t::kFleetReply, t::stream()),
      episodes_(participant, t::kEpisode, t::state_stream()) {
  for (int i = 0; i < spec_.robots; ++i) initial_.insert(RobotId("robot_" + std::to_string(i)));
}

std::vector<std::string> SimulatorRestarts::args() {
  poll();
  ServiceSpec s = spec_;
  if (!started_) {
    started_ = true;
    return service_args(s, "sim");
  }
  // An episode older than the first is another run's (a stale writer on the domain): nothing to resume from.
  if (episode_seen_ && *episode_seen_ >= spec_.first_episode) {
    const referee::EpisodeSeries rest =
        referee::EpisodeSeries{spec_.seed, spec_.first_episode, spec_.episodes}.resumed_at(*episode_seen_ + 1);
    s.first_episode = rest.first_number;
    s.seed = rest.base_seed;
    s.episodes = rest.count;
    log_("episode " + std::to_string(*episode_seen_) + " was lost with the simulator (its world lives only in its "
         "process); the restarted simulator starts episode " + std::to_string(s.first_episode));
  }
  for (const RobotId& id : known_) pending_.emplace(id, "comap-up-" + std::to_string(getpid()) + ":" + id.str());
  pending_since_ = std::chrono::steady_clock::now();
  last_sent_ = {};
  restarted_episode_ = s.first_episode;
  stepping_ = false;
  return service_args(s, "sim");
}

void SimulatorRestarts::poll() {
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
  while (auto e = episodes_.take()) {
    episode_seen_ = std::max(episode_seen_.value_or(0), e->episode());
    if (e->episode() >= restarted_episode_ && e->step() >= 1) stepping_ = true;
  }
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

}  // namespace comap::cli
