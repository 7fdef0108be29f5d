// comap-cyclone: a client of a comap fleet on Eclipse Cyclone DDS, a second
// DDS vendor, with the types idlc generates from comap's own IDL.
//
// It is what a robot stack on another vendor (ROS 2 on Cyclone, say) does to
// work with comap: it joins the fleet's domain, follows the services' health
// (services/health), the robots (fleet/robots), the map (map/snapshot) and
// the episode (sim/episode), and may ask the simulator for a robot
// (fleet/spawn) and wait for its answer (fleet/reply). Nothing of Fast DDS is
// linked here: what it reads and writes crosses the wire between two
// implementations of DDS-RTPS.
//
// The map is written with exclusive ownership (the strongest live mapping
// service's samples win): a reader must ask for exclusive ownership too, or
// it matches no writer and silently gets no map. --map-ownership shared
// shows that.
//
// On the loopback by default, as comap's default profile (loopback.xml):
// unicast discovery on 127.0.0.1, no multicast. $CYCLONEDDS_URI, where set,
// configures Cyclone instead (another network, for example).
#include <dds/dds.h>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include "comap/core/version.hpp"
#include "comap/msg/fleet.h"
#include "comap/msg/health.h"
#include "comap/msg/map.h"
#include "comap/msg/sim.h"

namespace {

using Clock = std::chrono::steady_clock;

// Cyclone's settings for the loopback: the peers are probed on the unicast
// discovery ports of participant indices 0..63, where comap's Fast DDS
// participants listen (loopback.xml probes 32 of them likewise).
constexpr const char* kLoopbackConfig =
    "<CycloneDDS><Domain Id=\"any\">"
    "<General><Interfaces><NetworkInterface address=\"127.0.0.1\" multicast=\"false\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>63</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "</Domain></CycloneDDS>";

/// Dies with Cyclone's reason when `rc` is an error.
dds_entity_t checked(dds_entity_t rc, const char* what) {
  if (rc < 0) {
    std::fprintf(stderr, "comap-cyclone: %s: %s\n", what, dds_strretcode(rc));
    std::exit(1);
  }
  return rc;
}

/// The QoS of comap's topics (services/dds/include/comap/dds/topics.hpp):
/// reliable; transient local where late joiners get the state; exclusive
/// ownership where the writer's is (the map).
dds_qos_t* qos(bool transient_local, int depth, bool exclusive) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  if (exclusive) dds_qset_ownership(q, DDS_OWNERSHIP_EXCLUSIVE);
  return q;
}

dds_entity_t endpoint(dds_entity_t participant, const dds_topic_descriptor_t* type, const char* name, bool writer,
                      bool transient_local, int depth, bool exclusive = false) {
  const dds_entity_t topic = checked(dds_create_topic(participant, type, name, nullptr, nullptr), name);
  dds_qos_t* q = qos(transient_local, depth, exclusive);
  const dds_entity_t e = writer ? dds_create_writer(participant, topic, q, nullptr)
                                : dds_create_reader(participant, topic, q, nullptr);
  dds_delete_qos(q);
  return checked(e, name);
}

/// Takes every sample waiting in `reader` and hands the valid ones to `on`.
template <class T, class F>
void take_all(dds_entity_t reader, F on) {
  void* samples[16] = {};
  dds_sample_info_t infos[16];
  for (;;) {
    const int n = dds_take(reader, samples, infos, 16, 16);
    if (n <= 0) return;
    for (int i = 0; i < n; ++i)
      if (infos[i].valid_data) on(*static_cast<const T*>(samples[i]));
    dds_return_loan(reader, samples, n);
  }
}

int matched_readers(dds_entity_t writer) {
  dds_publication_matched_status_t s{};
  dds_get_publication_matched_status(writer, &s);
  return static_cast<int>(s.current_count);
}

int matched_writers(dds_entity_t reader) {
  dds_subscription_matched_status_t s{};
  dds_get_subscription_matched_status(reader, &s);
  return static_cast<int>(s.current_count);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"A client of a comap fleet on Cyclone DDS: follows the services and the episode, and may add a robot"};
  std::uint32_t domain = 0;
  std::string spawn, near, map_ownership = "exclusive";
  double wait_s = 30;
  bool until_done = false;
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->envname("COMAP_DOMAIN");
  app.add_option("--spawn", spawn, "ask the simulator for a robot with this id, and wait for its answer");
  app.add_option("--near", near, "the robot the spawned one starts beside");
  app.add_flag("--until-done", until_done, "wait for the episode to end");
  app.add_option("--map-ownership", map_ownership,
                 "the map reader's ownership: exclusive (as its writers') or shared (which matches none)")
      ->check(CLI::IsMember({"exclusive", "shared"}));
  app.add_option("--wait", wait_s, "seconds to wait for all of it")->check(CLI::Range(0.1, 3600.0));
  app.set_version_flag("--version", comap::version_line("comap-cyclone"));
  CLI11_PARSE(app, argc, argv);

  const bool from_env = std::getenv("CYCLONEDDS_URI") && *std::getenv("CYCLONEDDS_URI");
  checked(dds_create_domain(domain, from_env ? nullptr : kLoopbackConfig), "cannot make the Cyclone DDS domain");
  const dds_entity_t participant = checked(dds_create_participant(domain, nullptr, nullptr), "cannot join the domain");

  const dds_entity_t health = endpoint(participant, &comap_msg_ServiceHealth_desc, "services/health", false, true, 1);
  const dds_entity_t episodes = endpoint(participant, &comap_msg_EpisodeStatus_desc, "sim/episode", false, true, 64);
  const dds_entity_t robots = endpoint(participant, &comap_msg_RobotInfo_desc, "fleet/robots", false, true, 1);
  const dds_entity_t maps = endpoint(participant, &comap_msg_MapSnapshot_desc, "map/snapshot", false, true, 1,
                                     map_ownership == "exclusive");
  const dds_entity_t requests = endpoint(participant, &comap_msg_SpawnRequest_desc, "fleet/spawn", true, false, 64);
  const dds_entity_t replies = endpoint(participant, &comap_msg_FleetReply_desc, "fleet/reply", false, false, 64);

  const std::string request_id = "cyclone-" + std::to_string(getpid());
  std::map<std::string, std::string> services;  // name -> state
  std::map<std::string, std::string> fleet;     // robot id -> source
  std::optional<std::uint32_t> map_version;     // of the snapshot last printed
  bool asked = false, answered = spawn.empty(), done = false;
  int code = 1;
  std::optional<std::uint32_t> last_step;  // of the status last printed
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<int>(wait_s * 1000));
  while (Clock::now() < deadline) {
    take_all<comap_msg_ServiceHealth>(health, [&](const comap_msg_ServiceHealth& h) {
      auto& state = services[h.service];
      if (state != h.state) std::printf("service %s (%s): %s\n", h.service, h.kind, h.state);
      state = h.state;
    });
    take_all<comap_msg_RobotInfo>(robots, [&](const comap_msg_RobotInfo& r) {
      if (fleet.emplace(r.robot_id, r.source).second) std::printf("robot %s (%s)\n", r.robot_id, r.source);
    });
    take_all<comap_msg_MapSnapshot>(maps, [&](const comap_msg_MapSnapshot& m) {
      if (map_version && m.version < *map_version + 100) return;  // the first, then one every 100 versions
      map_version = m.version;
      std::printf("map snapshot: version %u at step %u, %u x %u cells of %.3f m, %u bytes (%s)\n", m.version, m.step,
                  m.frame.width, m.frame.height, m.frame.resolution, m.data._length, m.encoding);
    });
    take_all<comap_msg_EpisodeStatus>(episodes, [&](const comap_msg_EpisodeStatus& e) {
      // The first status, one every 100 steps, and the last.
      if (last_step && e.done == done && e.step < *last_step + 100) return;
      last_step = e.step;
      done = e.done;
      std::printf("episode %u on %s: step %u of %u, coverage %.3f %%%s%s\n", e.episode, e.scene, e.step, e.max_steps,
                  e.coverage_pct, e.done ? ", done: " : "", e.done ? e.reason : "");
    });
    // Ask once both directions are matched: the request's reader (the
    // simulator's) and the reply's writer.
    if (!asked && !spawn.empty() && matched_readers(requests) > 0 && matched_writers(replies) > 0) {
      comap_msg_SpawnRequest r{};
      r.request_id = const_cast<char*>(request_id.c_str());
      r.robot_id = const_cast<char*>(spawn.c_str());
      r.near_robot_id = const_cast<char*>(near.c_str());
      checked(dds_write(requests, &r), "cannot write the spawn request");
      asked = true;
    }
    take_all<comap_msg_FleetReply>(replies, [&](const comap_msg_FleetReply& r) {
      if (request_id != r.request_id) return;
      answered = true;
      if (r.ok) std::printf("robot '%s' added\n", r.robot_id);
      else std::printf("robot '%s' refused: %s\n", spawn.c_str(), r.error);
      if (!r.ok) code = 2;
    });
    if (answered && (done || !until_done) && !services.empty()) {
      if (code != 2) code = 0;
      break;
    }
    std::fflush(stdout);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!map_version) std::printf("no map snapshot\n");
  if (code == 1)
    std::fprintf(stderr, "comap-cyclone: gave up after %g s (%zu services seen%s%s)\n", wait_s, services.size(),
                 !answered ? ", no answer to the spawn request" : "", until_done && !done ? ", episode not done" : "");
  dds_delete(participant);
  dds_delete(DDS_CYCLONEDDS_HANDLE);
  return code;
}
