// The services over DDS against the in-process episode, on the same scene,
// seed and horizon.
//   bench_services lockstep [--scene S] [--steps N] [--robots 3,32] [--repeat K] [--no-probe]
//                           [--set KEY=VALUE ...] [--against DIR]
//       per-step time in process and in lockstep over DDS for 3 and 32
//       robots (the overhead is the difference), the latency from a depth
//       frame published to its map update received, and bytes per step on
//       each topic; --against also runs the services of another build (DIR)
//       in turn, to compare two builds
//   bench_services realtime [--robots 32] [--rate-hz 5] [--minutes 10]
//       real-time mode: steps run and missed, CPU and memory of each service
// The services run as processes from build/bin, on the loopback profile, on
// a domain leased for the run (dds::DomainLease).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/topics.hpp"
#include "comap/episode/episode.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/healthPubSubTypes.h"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "comap/sim/scene_source.hpp"
#include "services.hpp"

namespace comap {
namespace {

namespace fs = std::filesystem;
namespace t = dds::topics;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// The three services on a domain no test or other run holds, logging into
/// a temporary folder.
struct Services {
  dds::DomainLease lease = acquire_domain();
  fs::path dir = fs::temp_directory_path() / ("comap-bench-services-" + std::to_string(getpid()));
  cli::ServiceSpec spec;
  std::vector<cli::ChildProcess> children;

  static dds::DomainLease acquire_domain() {
    auto lease = dds::DomainLease::acquire(1, 200);
    if (!lease) throw std::runtime_error("every DDS domain in 1..200 is held");
    return std::move(*lease);
  }

  Services(const Config& config, const std::string& scene, int robots, int max_steps, const std::string& mode,
           double rate_hz, int episodes = 1, const std::string& programs = COMAP_BIN_DIR) {
    fs::create_directories(dir);
    spec.domain = lease.domain();
    spec.config_file = (dir / "config.yaml").string();
    std::ofstream(spec.config_file) << to_yaml(config);
    spec.scene = scene, spec.seed = config.seed, spec.robots = robots, spec.max_steps = max_steps;
    spec.mode = mode, spec.rate_hz = rate_hz, spec.episodes = episodes;
    spec.log_dir = dir.string(), spec.log_level = "warn", spec.program_dir = programs;
    children = cli::start_services(spec);
  }
};

/// Wall time per step of the in-process episode, from step 1 to the end.
double inproc_ms_per_step(const Config& config, const std::string& scene, int max_steps) {
  episode::EpisodeOptions o;
  o.config = config;
  o.global_planner = "coscan";
  o.max_steps = max_steps;
  episode::Episode ep(sim::resolve_scene(scene, config).build(), o);
  ep.step();
  const auto t0 = Clock::now();
  const int first = ep.step_count();
  while (!ep.done()) ep.step();
  return seconds(Clock::now() - t0) * 1e3 / std::max(1, ep.step_count() - first);
}

/// Bytes and samples seen on one topic.
struct Traffic {
  std::uint64_t bytes = 0, samples = 0;
};

template <class PubSub>
struct Probe {
  using M = typename PubSub::type;
  std::unique_ptr<dds::Reader<PubSub>> reader;
  Traffic traffic;
  Probe(dds::Participant& p, const char* topic, const dds::EndpointQos& q)
      : reader(std::make_unique<dds::Reader<PubSub>>(p, topic, q)) {}
  template <class F>
  void poll(F&& on_sample) {
    while (auto m = reader->take()) {
      traffic.bytes += M::getCdrSerializedSize(*m);
      ++traffic.samples;
      on_sample(*m);
    }
  }
  void poll() {
    poll([](const M&) {});
  }
};

struct LockstepRun {
  double ms_per_step = 0;
  int steps = 0;
  std::vector<double> latency_ms;               // depth frame received -> its map patch received
  std::vector<std::pair<std::string, Traffic>> traffic;
};

LockstepRun run_lockstep(const Config& config, const std::string& scene, int robots, int max_steps, bool probe,
                         const std::string& programs = COMAP_BIN_DIR) {
  Services s(config, scene, robots, max_steps, "lockstep", 5, 1, programs);
  dds::Participant p(s.spec.domain, "bench_services");
  dds::Reader<msg::EpisodeStatusPubSubType> status(p, t::kEpisode, t::state_stream());
  std::optional<Probe<msg::DepthFramePubSubType>> depth;
  std::optional<Probe<msg::RobotPosePubSubType>> pose;
  std::optional<Probe<msg::SimTickPubSubType>> clock;
  std::optional<Probe<msg::MapPatchPubSubType>> patch;
  std::optional<Probe<msg::MapSnapshotPubSubType>> snapshot;
  std::optional<Probe<msg::ActionCommandPubSubType>> actions;
  std::optional<Probe<msg::GoalAssignmentPubSubType>> goals;
  std::optional<Probe<msg::PlannerStatusPubSubType>> planner;
  if (probe) {
    depth.emplace(p, t::kDepth, t::sensors(false));
    pose.emplace(p, t::kPose, t::poses(false));
    clock.emplace(p, t::kClock, t::steps());
    patch.emplace(p, t::kMapUpdates, t::map_updates());
    snapshot.emplace(p, t::kMapSnapshot, t::map_snapshot());
    actions.emplace(p, t::kActions, t::in(t::steps(), t::kEveryRobot));
    goals.emplace(p, t::kGoals, t::in(t::state_stream(), t::kEveryRobot));
    planner.emplace(p, t::kPlannerStatus, t::steps());
  }
  // The probe stamps samples as they come, so it sleeps on the readers.
  // Without it, the bench looks ten times a second: the simulator's own send
  // times (source timestamps) time the steps, and a bench woken by every
  // step's status would take CPU from the services it measures.
  dds::Waiter waiter;
  if (probe) {
    waiter.add(status);
    waiter.add(*depth->reader);
    waiter.add(*patch->reader);
  }
  std::map<std::uint32_t, Clock::time_point> first_frame;
  std::vector<double> latency_ms;
  std::optional<std::int64_t> t_first_ns;  // the simulator's clock
  std::int64_t t_last_ns = 0;
  int first_step = 0, last_step = 0;
  std::uint64_t status_bytes = 0, status_samples = 0;
  bool done = false;
  const auto deadline = Clock::now() + 30min;
  while (!done && Clock::now() < deadline) {
    while (auto sample = status.take_sample()) {
      if (!sample->data) continue;
      const msg::EpisodeStatus& e = *sample->data;
      const std::int64_t sent_ns = sample->info.source_timestamp.to_ns();
      status_bytes += msg::EpisodeStatus::getCdrSerializedSize(e);
      ++status_samples;
      if (e.step() >= 1 && !t_first_ns) t_first_ns = sent_ns, first_step = static_cast<int>(e.step());
      last_step = static_cast<int>(e.step());
      t_last_ns = sent_ns;
      done = e.done();
    }
    if (probe) {
      const auto now = Clock::now();
      depth->poll([&](const msg::DepthFrame& f) { first_frame.try_emplace(f.step(), now); });
      patch->poll([&](const msg::MapPatch& m) {
        if (auto it = first_frame.find(m.step()); it != first_frame.end())
          latency_ms.push_back(seconds(now - it->second) * 1e3);
      });
      pose->poll(), clock->poll(), snapshot->poll(), actions->poll(), goals->poll(), planner->poll();
    }
    for (auto& c : s.children)
      if (!c.running()) {
        std::fprintf(stderr, "bench_services: %s exited (%d); see %s\n", c.name().c_str(), c.exit_code(),
                     c.log_path().c_str());
        std::exit(1);
      }
    if (probe) waiter.wait(50ms);
    else std::this_thread::sleep_for(100ms);
  }
  LockstepRun r;
  r.steps = last_step;
  r.ms_per_step = t_first_ns ? (t_last_ns - *t_first_ns) * 1e-6 / std::max(1, last_step - first_step) : 0;
  r.latency_ms = std::move(latency_ms);
  if (probe) {
    r.traffic = {{"sensor/depth", depth->traffic},  {"state/pose", pose->traffic},     {"sim/clock", clock->traffic},
                 {"map/updates", patch->traffic},   {"map/snapshot", snapshot->traffic}, {"control/actions", actions->traffic},
                 {"plan/goals", goals->traffic},    {"plan/status", planner->traffic},
                 {"sim/episode", {status_bytes, status_samples}}};
  }
  return r;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

int lockstep(Config config, const std::string& scene, int steps, const std::vector<int>& fleet_sizes, bool probe,
             int repeats, const std::string& against) {
  std::printf("scene %s, %d steps (the horizon), coscan; per step from step 1 to the end; in process and over DDS\n"
              "in turn, %d time(s) per fleet size (this machine is shared: the median of the overheads is the figure)\n\n",
              scene.c_str(), steps, repeats);
  std::printf("| robots | run | in process ms/step | lockstep over DDS ms/step | overhead ms/step | ratio |%s\n"
              "|---|---|---|---|---|---|%s\n",
              against.empty() ? "" : " services of --against ms/step | their overhead |",
              against.empty() ? "" : "---|---|");
  for (int robots : fleet_sizes) {
    config.episode.robots = robots;
    std::vector<double> overheads, ratios, their_overheads;
    for (int k = 1; k <= repeats; ++k) {
      const double local = inproc_ms_per_step(config, scene, steps);
      const LockstepRun dds = run_lockstep(config, scene, robots, steps, false);
      overheads.push_back(dds.ms_per_step - local);
      ratios.push_back(dds.ms_per_step / local);
      std::printf("| %d | %d | %.2f | %.2f | %+.2f | %.2fx |", robots, k, local, dds.ms_per_step,
                  dds.ms_per_step - local, dds.ms_per_step / local);
      if (!against.empty()) {
        const LockstepRun theirs = run_lockstep(config, scene, robots, steps, false, against);
        their_overheads.push_back(theirs.ms_per_step - local);
        std::printf(" %.2f | %+.2f |", theirs.ms_per_step, theirs.ms_per_step - local);
      }
      std::printf("\n");
      std::fflush(stdout);
    }
    if (repeats > 1) {
      std::printf("| %d | median | | | %+.2f | %.2fx |", robots, percentile(overheads, 0.5), percentile(ratios, 0.5));
      if (!against.empty()) std::printf(" | %+.2f |", percentile(their_overheads, 0.5));
      std::printf("\n");
    }
  }
  if (!probe) return 0;
  config.episode.robots = 3;
  const LockstepRun probed = run_lockstep(config, scene, 3, steps, true);
  std::printf("\nwith a probe on every topic (3 robots, %d steps):\n\n", probed.steps);
  std::printf("| depth frame received -> its map update received | median | p95 | max |\n|---|---|---|---|\n");
  std::printf("| ms (%zu steps) | %.2f | %.2f | %.2f |\n\n", probed.latency_ms.size(), percentile(probed.latency_ms, 0.5),
              percentile(probed.latency_ms, 0.95), percentile(probed.latency_ms, 1.0));
  std::printf("| topic | samples | bytes per step (CDR payload) |\n|---|---|---|\n");
  double total = 0;
  for (const auto& [name, tr] : probed.traffic) {
    const double per = static_cast<double>(tr.bytes) / std::max(1, probed.steps);
    total += per;
    std::printf("| %s | %llu | %.0f |\n", name.c_str(), static_cast<unsigned long long>(tr.samples), per);
  }
  std::printf("| all | | %.0f |\n", total);
  return 0;
}

/// CPU seconds (user + system) and resident memory of a process.
struct Usage {
  double cpu_s = 0;
  double rss_mb = 0;
};
Usage usage_of(pid_t pid) {
  Usage u;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(stat, line);
  const auto close = line.rfind(')');
  std::istringstream rest(line.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  u.cpu_s = static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) u.rss_mb = std::stod(line.substr(6)) / 1024.0;
  return u;
}

int realtime(const std::string& scene, int robots, double rate_hz, double minutes) {
  Config config;
  config.seed = 1;
  config.episode.robots = robots;
  // Episode after episode (the k-th with seed + k) until the time is up: an
  // episode of 32 robots ends before 10 minutes on any preset.
  Services s(config, scene, robots, 0, "realtime", rate_hz, 0);
  dds::Participant p(s.spec.domain, "bench_services");
  dds::Reader<msg::EpisodeStatusPubSubType> status(p, t::kEpisode, t::state_stream());
  dds::Reader<msg::ServiceHealthPubSubType> health(p, t::kHealth, t::presence());
  std::printf("real time: %s, %d robots at %.1f Hz for %.1f minutes (%.0f steps), episode after episode\n",
              scene.c_str(), robots, rate_hz, minutes, minutes * 60 * rate_hz);
  std::fflush(stdout);
  std::optional<Clock::time_point> t0;
  std::map<std::string, Usage> start_usage, peak;
  std::string sim_detail;
  std::map<std::uint32_t, int> steps_of;  // by episode
  std::map<std::uint32_t, std::pair<double, std::string>> end_of;  // coverage and why, by episode
  int last_print = -1;
  auto total_steps = [&] {
    int n = 0;
    for (const auto& [e, k] : steps_of) n += k;
    return n;
  };
  while (!t0 || seconds(Clock::now() - *t0) < minutes * 60) {
    while (auto e = status.take()) {
      if (!t0 && e->step() >= 1) {
        t0 = Clock::now();
        for (auto& c : s.children) start_usage[c.name()] = usage_of(c.pid());
      }
      steps_of[e->episode()] = static_cast<int>(e->step());
      if (e->done()) end_of[e->episode()] = {e->coverage_pct(), e->reason()};
    }
    while (auto h = health.take())
      if (h->service() == "sim") sim_detail = h->detail();
    for (auto& c : s.children) {
      if (!c.running()) {
        std::fprintf(stderr, "bench_services: %s exited (%d); see %s\n", c.name().c_str(), c.exit_code(),
                     c.log_path().c_str());
        return 1;
      }
      const Usage u = usage_of(c.pid());
      peak[c.name()].rss_mb = std::max(peak[c.name()].rss_mb, u.rss_mb);
    }
    if (total_steps() / 300 > last_print / 300) {
      last_print = total_steps();
      std::fprintf(stderr, "  step %d (episode %u): %s\n", last_print, steps_of.empty() ? 0 : steps_of.rbegin()->first,
                   sim_detail.c_str());
    }
    std::this_thread::sleep_for(20ms);
  }
  const double wall = t0 ? seconds(Clock::now() - *t0) : 0;
  for (int i = 0; i < 20; ++i) {
    while (auto h = health.take())
      if (h->service() == "sim") sim_detail = h->detail();
    std::this_thread::sleep_for(20ms);
  }
  const int steps = total_steps();
  std::printf("\n%d steps in %.1f s (%.2f Hz) over %zu episodes; simulator: %s\n", steps, wall,
              steps / std::max(wall, 1e-9), steps_of.size(), sim_detail.c_str());
  for (const auto& [e, k] : steps_of)
    if (auto it = end_of.find(e); it != end_of.end())
      std::printf("  episode %u: %d steps, coverage %.1f %%, %s\n", e, k, it->second.first, it->second.second.c_str());
    else
      std::printf("  episode %u: %d steps when the time was up\n", e, k);
  std::printf("\n");
  std::printf("| service | CPU (share of one core) | peak resident memory MB |\n|---|---|---|\n");
  for (auto& c : s.children) {
    const Usage u = usage_of(c.pid());
    std::printf("| %s | %.0f %% | %.0f |\n", c.name().c_str(), 100 * (u.cpu_s - start_usage[c.name()].cpu_s) / wall,
                peak[c.name()].rss_mb);
  }
  return 0;
}

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  CLI::App app{"bench_services: the DDS services against the in-process episode"};
  app.require_subcommand(1);
  std::string scene = "mp3d-large:1";
  int steps = 300, robots = 32;
  double rate = 5.0, minutes = 10.0;
  auto* ls = app.add_subcommand("lockstep", "overhead per step, latency, bytes per topic");
  ls->add_option("--scene", scene);
  ls->add_option("--steps", steps);
  std::vector<int> fleet_sizes{3, 32};
  bool no_probe = false;
  ls->add_option("--robots", fleet_sizes, "fleet sizes to time")->delimiter(',');
  ls->add_flag("--no-probe", no_probe, "skip the latency and bytes run");
  int repeats = 1;
  ls->add_option("--repeat", repeats, "runs per fleet size, in process and over DDS in turn")->check(CLI::PositiveNumber);
  std::vector<std::string> overrides;
  ls->add_option("--set", overrides, "override one config key for both runs, e.g. --set sim.threads=1");
  std::string against;
  ls->add_option("--against", against,
                 "a folder with another build's comap-sim, comap-mapping and comap-planner, run in turn with this "
                 "build's (to compare two builds on this noisy machine)")
      ->check(CLI::ExistingDirectory);
  auto* rt = app.add_subcommand("realtime", "real-time mode: missed steps, CPU, memory");
  rt->add_option("--scene", scene);
  rt->add_option("--robots", robots);
  rt->add_option("--rate-hz", rate);
  rt->add_option("--minutes", minutes);
  CLI11_PARSE(app, argc, argv);
  if (*ls) {
    comap::Config config;
    config.seed = 1;
    for (const auto& o : overrides) comap::apply_override(config, o);
    return comap::lockstep(config, scene, steps, fleet_sizes, !no_probe, repeats, against);
  }
  return comap::realtime(scene, robots, rate, minutes);
}
