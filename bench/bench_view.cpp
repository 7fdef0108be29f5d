// The live view under load: `comap up` in real time (5 steps a second) with
// 3 and with 32 robots, `comap view` on it, and this process as one client
// subscribed to every channel (as the page is) and as a DDS reader of
// state/pose. For each fleet: the bytes and messages a second the client
// gets, by channel; the latency from the last pose of a step arriving on DDS
// (here) to the robots message of that step arriving on the socket (the
// view's reading, JSON and WebSocket on top of DDS); the same for the map,
// from a map/updates patch arriving here to the first map or map/tiles
// message of that version; and the view's CPU.
//   bench_view [--seconds S] [--robots 3,32]
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "../tests/file_contents.hpp"
#include "../tests/foxglove_client.hpp"
#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "services.hpp"

namespace comap {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;
namespace t = dds::topics;

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

/// utime + stime of `pid`, in seconds.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(stat.substr(stat.rfind(')') + 2));
  std::string f;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> f; ++i)
    if (i == 14 || i == 15) ticks += std::stod(f);
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct Row {
  int robots{0};
  double seconds{0};
  std::map<std::string, std::pair<double, int>> by_channel;  // bytes, messages
  std::vector<double> latency_ms, map_latency_ms;
  double view_cpu_pct{0};
  int seen_robots{0};
};

Row measure(int robots, double seconds) {
  const fs::path dir = fs::temp_directory_path() / ("bench_view_" + std::to_string(getpid()) + "_" + std::to_string(robots));
  fs::create_directories(dir);
  auto lease = dds::DomainLease::acquire(1, 200);
  if (!lease) throw Exception(ErrorCode::kFailedPrecondition, "every DDS domain in 1..200 is held");
  const std::string domain = std::to_string(lease->domain());
  const std::string comap = std::string(COMAP_BIN_DIR) + "/comap";
  dds::Participant participant(lease->domain(), "bench_view");
  dds::Reader<msg::RobotPosePubSubType> poses(participant, t::kPose, t::poses(true));
  dds::Reader<msg::MapPatchPubSubType> patches(participant, t::kMapUpdates, t::map_updates());
  cli::ChildProcess up("comap up", comap,
                       {"up", "--domain", domain, "--out", (dir / "up").string(), "--scene", "mp3d-large:1", "--planner",
                        "greedy", "--robots", std::to_string(robots), "--seed", "1", "--no-restart", "--log-level", "warn"},
                       (dir / "up.log").string());
  cli::ChildProcess view("comap view", comap, {"view", "--domain", domain, "--port", "0"}, (dir / "view.log").string());
  const std::uint16_t port = testing::view_port_from_log((dir / "view.log").string(), [&] { return view.running(); });
  if (port == 0) throw Exception(ErrorCode::kInternal, "comap view printed no address");

  testing::FoxgloveClient client(port);
  std::map<std::uint32_t, std::string> topic_of;
  json subscriptions = json::array();
  for (int i = 0; i < 2; ++i) {  // serverInfo, then advertise
    const auto m = client.read_text();
    if (m && (*m)["op"] == "advertise")
      for (const json& c : (*m)["channels"]) {
        topic_of[c["id"]] = c["topic"];
        subscriptions.push_back({{"id", c["id"]}, {"channelId", c["id"]}});
      }
  }
  client.send_text(json{{"op", "subscribe"}, {"subscriptions", subscriptions}}.dump());

  // Arrival of each step's poses and each map version on DDS, taken by a
  // thread of its own: the time the last pose of the step came.
  std::mutex mutex;
  std::map<int, Clock::time_point> pose_arrival;
  std::map<int, int> poses_of_step;
  std::map<std::uint32_t, Clock::time_point> patch_arrival;  // by map version
  std::atomic<bool> stop{false};
  std::thread pose_thread([&] {
    while (!stop) {
      while (auto p = poses.take()) {
        std::lock_guard lock(mutex);
        const int step = static_cast<int>(p->step());
        pose_arrival[step] = Clock::now();
        ++poses_of_step[step];
      }
      while (auto p = patches.take()) {
        std::lock_guard lock(mutex);
        if (!patch_arrival.empty() && p->version() < patch_arrival.rbegin()->first) patch_arrival.clear();  // a new episode
        patch_arrival.emplace(p->version(), Clock::now());
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  struct Joiner {
    std::atomic<bool>& stop;
    std::thread& thread;
    ~Joiner() {
      stop = true;
      thread.join();
    }
  } joiner{stop, pose_thread};
  // Warm up: until the robots channel lists the whole fleet.
  Row row;
  row.robots = robots;
  for (auto until = Clock::now() + 120s; Clock::now() < until && row.seen_robots < robots;) {
    auto f = client.read();
    if (!f) throw Exception(ErrorCode::kInternal, "the view closed the connection");
    const auto m = f->text ? std::nullopt : testing::message_of(f->data);
    if (m && topic_of[m->first] == "robots") row.seen_robots = static_cast<int>(json::parse(m->second)["robots"].size());
  }
  const double cpu0 = cpu_seconds(view.pid());
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    auto f = client.read();
    if (!f) throw Exception(ErrorCode::kInternal, "the view closed the connection");
    const auto arrived = Clock::now();
    const auto m = f->text ? std::nullopt : testing::message_of(f->data);
    if (!m) continue;
    const std::uint32_t sub = m->first;
    auto& [bytes, count] = row.by_channel[topic_of[sub]];
    bytes += static_cast<double>(f->data.size());
    ++count;
    if (topic_of[sub] == "map" || topic_of[sub] == "map/tiles") {
      const std::uint32_t version = json::parse(m->second)["map_version"];
      std::lock_guard lock(mutex);
      if (auto it = patch_arrival.find(version); it != patch_arrival.end())
        row.map_latency_ms.push_back(std::chrono::duration<double, std::milli>(arrived - it->second).count());
    }
    if (topic_of[sub] == "robots") {
      const int step = json::parse(m->second)["step"];
      std::lock_guard lock(mutex);
      if (auto it = pose_arrival.find(step); it != pose_arrival.end() && poses_of_step[step] >= robots)
        row.latency_ms.push_back(std::chrono::duration<double, std::milli>(arrived - it->second).count());
    }
  }
  row.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  row.view_cpu_pct = 100.0 * (cpu_seconds(view.pid()) - cpu0) / row.seconds;
  view.stop();
  up.stop();
  fs::remove_all(dir);
  return row;
}

int run(int argc, char** argv) {
  double seconds = 20;
  std::vector<int> fleets = {3, 32};
  CLI::App app{"bench_view: comap view under a running fleet"};
  app.add_option("--seconds", seconds, "measured time per fleet, after the view lists every robot")->check(CLI::Range(2.0, 600.0));
  app.add_option("--robots", fleets, "fleet sizes")->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  std::printf("comap view on comap up (mp3d-large:1, greedy, real time at 5 steps/s), one client subscribed to every channel\n\n");
  std::printf("| robots | bytes/s to the client | messages/s | map bytes/s | map/tiles bytes/s | map/recent bytes/s | robots bytes/s | pose on DDS -> robots message, median / p90 (ms) | map patch on DDS -> map message, median / p90 (ms) | view CPU (%% of a core) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const int robots : fleets) {
    const Row r = measure(robots, seconds);
    double bytes = 0;
    int messages = 0;
    for (const auto& [topic, bm] : r.by_channel) bytes += bm.first, messages += bm.second;
    auto rate = [&](const char* topic) { return r.by_channel.count(topic) ? r.by_channel.at(topic).first / r.seconds : 0.0; };
    std::printf("| %d | %.0f | %.1f | %.0f | %.0f | %.0f | %.0f | %.1f / %.1f (%zu steps) | %.1f / %.1f (%zu maps) | %.1f |\n", robots,
                bytes / r.seconds, messages / r.seconds, rate("map"), rate("map/tiles"), rate("map/recent"), rate("robots"),
                percentile(r.latency_ms, 0.5), percentile(r.latency_ms, 0.9), r.latency_ms.size(),
                percentile(r.map_latency_ms, 0.5), percentile(r.map_latency_ms, 0.9), r.map_latency_ms.size(),
                r.view_cpu_pct);
    std::fflush(stdout);
  }
  std::printf("\nThe robots message of a step is built at the view's next 5 Hz tick after that step's poses came: the\n"
              "latency includes up to one tick (200 ms) of waiting by design. The map goes out once a second (the whole\n"
              "map every 5 s, the tiles changed since then in between), its newest version only; a version comes each\n"
              "step (200 ms), so the one sent is up to a step old by design. This client subscribes to every channel,\n"
              "map/recent (Foxglove Studio's) too, which the page does not.\n");
  return 0;
}

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  try {
    return comap::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_view: %s\n", e.what());
    return 1;
  }
}
