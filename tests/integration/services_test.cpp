// The services as real processes on the DDS loopback, each test on a random
// domain: lockstep runs against the in-process episode (one on a map larger
// than the paper's, one across two hosts), robots joining and leaving mid-run, kill -9 of the planner and of the mapping primary, and
// malformed messages from a test publisher.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "comap/core/rng.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/domain_lease.hpp"
#include "comap/dds/topics.hpp"
#include "comap/episode/eval.hpp"
#include "comap/plot/learning.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "comap/msg/healthPubSubTypes.h"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/trainPubSubTypes.h"
#include "../unit/sim/office_floor_plan.hpp"
#include "recorder.hpp"
#include "services.hpp"
#include "../file_contents.hpp"
#include "../containers.hpp"
#include "../two_hosts.hpp"

namespace comap {
namespace {

namespace fs = std::filesystem;
namespace t = dds::topics;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

/// A domain in 1..200 that no other test holds (the e2e tests of the comap
/// command keep 220..232 for themselves).
dds::DomainLease lease_domain() {
  auto lease = dds::DomainLease::acquire(1, 200);
  if (!lease) throw std::runtime_error("every DDS domain in 1..200 is held by another test");
  return std::move(*lease);
}

/// One run of the services: a domain, a folder for the config and the logs,
/// the children, and a participant of the test's own with a recorder.
class ServiceRun {
 public:
  ServiceRun(const std::string& name, const Config& config, bool realtime = false)
      : realtime_(realtime),
        lease_(lease_domain()),
        domain_(lease_.domain()),
        dir_(fs::temp_directory_path() / ("comap-" + name + "-" + std::to_string(getpid()))) {
    fs::remove_all(dir_);  // a folder left by an earlier process with this pid: its logs and state are not ours
    fs::create_directories(dir_);
    config_file_ = (dir_ / "config.yaml").string();
    std::ofstream(config_file_) << to_yaml(config);
    participant_ = std::make_unique<dds::Participant>(domain_, "services_test");
    recorder_ = std::make_unique<cli::Recorder>(*participant_, realtime);
  }
  ~ServiceRun() {
    for (auto& [name, p] : children_) p.stop();
  }

  std::uint32_t domain() const { return domain_; }
  dds::Participant& participant() { return *participant_; }
  cli::Recorder& recorder() { return *recorder_; }

  /// `runner`: a program and its arguments that run the service (on another
  /// host: "ip netns exec NS"; in a container: "podman run ... IMAGE"), or
  /// none; `bin_dir`: where the program is, for the runner.
  void start(const std::string& name, const std::string& program, std::vector<std::string> args,
             std::vector<std::string> runner = {}, const std::string& bin_dir = COMAP_BIN_DIR) {
    args.insert(args.begin(), {"--domain", std::to_string(domain_), "--config", config_file_});
    if (auto p = profiles_.find(name); p != profiles_.end()) args.insert(args.end(), {"--profile", p->second});
    if (std::find(args.begin(), args.end(), "--log-level") == args.end()) args.insert(args.end(), {"--log-level", "info"});
    std::string path = bin_dir + "/" + program;
    if (!runner.empty()) {
      args.insert(args.begin(), path);
      args.insert(args.begin(), runner.begin() + 1, runner.end());
      path = runner.front();
    }
    children_.insert_or_assign(name, cli::ChildProcess(name, path, args, (dir_ / (name + ".log")).string()));
  }
  /// The three services. A real-time run steps at 20 Hz, slow enough for a
  /// test to act mid-run; its sensors go best effort.
  void start_all(const std::string& scene, std::uint64_t seed, const std::string& planner,
                 std::vector<std::string> sim_args = {}) {
    start("mapping", "comap-mapping", realtime_ ? std::vector<std::string>{"--best-effort"} : std::vector<std::string>{});
    std::vector<std::string> planner_args{"--planner", planner, "--seed", std::to_string(seed)};
    if (realtime_) planner_args.push_back("--realtime");
    start("planner", "comap-planner", planner_args);
    sim_args.insert(sim_args.end(), {"--scene", scene, "--seed", std::to_string(seed)});
    if (realtime_) sim_args.insert(sim_args.end(), {"--mode", "realtime", "--rate-hz", "20"});
    start("sim", "comap-sim", sim_args);
  }
  /// The DDS profile the service `name` starts with (else the environment's
  /// or the default).
  void use_profile(const std::string& name, const std::string& profile) { profiles_[name] = profile; }
  cli::ChildProcess& child(const std::string& name) { return children_.at(name); }
  /// kill -9, as a crash would; the run goes on without it.
  void crash(const std::string& name) {
    children_.at(name).kill_hard();
    children_.erase(name);
  }
  std::string path(const std::string& file) const { return (dir_ / file).string(); }
  /// The run's folder: its config and the services' logs.
  const fs::path& dir() const { return dir_; }
  std::string log(const std::string& name) const { return testing::read_text(dir_ / (name + ".log")); }

  /// Polls the recorder until `until` holds or `timeout` passes; fails the
  /// test if a child dies on the way.
  bool wait(const std::function<bool()>& until, std::chrono::seconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      recorder_->poll();
      if (until()) return true;
      for (auto& [name, p] : children_)
        if (!p.running()) {
          ADD_FAILURE() << name << " exited with code " << p.exit_code() << ":\n" << log(name);
          return false;
        }
      std::this_thread::sleep_for(1ms);
    }
    return false;
  }
  int step() const { return recorder_->status() ? static_cast<int>(recorder_->status()->step()) : -1; }

 private:
  bool realtime_;
  dds::DomainLease lease_;
  std::uint32_t domain_;
  fs::path dir_;
  std::string config_file_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<cli::Recorder> recorder_;
  std::map<std::string, cli::ChildProcess> children_;
  std::map<std::string, std::string> profiles_;
};

Config config_with_seed(std::uint64_t seed) {
  Config c;
  c.seed = seed;
  return c;
}

/// The in-process episode of the same scene, seed and planner.
episode::EpisodeResult in_process(const Config& config, const std::string& scene, const std::string& planner) {
  episode::EpisodeOptions o;
  o.config = config;
  o.global_planner = planner;
  episode::Episode ep(sim::resolve_scene(scene, config).build(), o);
  return ep.run();
}

/// Every step, pose, goal and coverage value the same.
void expect_same_run(const episode::EpisodeResult& dds, const episode::EpisodeResult& local) {
  EXPECT_EQ(dds.steps, local.steps);
  EXPECT_EQ(dds.terminated_by, local.terminated_by);
  EXPECT_EQ(dds.coverage_pct, local.coverage_pct);
  EXPECT_EQ(dds.coverage_curve, local.coverage_curve);
  EXPECT_EQ(dds.global_plans, local.global_plans);
  EXPECT_EQ(dds.bumps, local.bumps);
  ASSERT_EQ(dds.robot_records.size(), local.robot_records.size());
  for (std::size_t i = 0; i < local.robot_records.size(); ++i) {
    const auto& a = dds.robot_records[i];
    const auto& b = local.robot_records[i];
    EXPECT_EQ(a.id, b.id);
    ASSERT_EQ(a.trajectory.size(), b.trajectory.size()) << a.id;
    for (std::size_t k = 0; k < b.trajectory.size(); ++k) {
      EXPECT_EQ(a.trajectory[k].x, b.trajectory[k].x) << a.id << " step " << k;
      EXPECT_EQ(a.trajectory[k].y, b.trajectory[k].y) << a.id << " step " << k;
      EXPECT_EQ(a.trajectory[k].theta, b.trajectory[k].theta) << a.id << " step " << k;
      if (::testing::Test::HasFailure()) return;
    }
    ASSERT_EQ(a.goals.size(), b.goals.size()) << a.id;
    for (std::size_t k = 0; k < b.goals.size(); ++k) EXPECT_EQ(a.goals[k], b.goals[k]);
  }
}

/// Waits for the end of the run and for the recorder to take its last samples:
/// the planner's last status may come after the simulator's end (from
/// another host; a lost packet is repaired within a heartbeat or two).
episode::EpisodeResult final_result(ServiceRun& run, const std::string& planner, std::uint64_t seed) {
  EXPECT_TRUE(run.wait([&] { return run.recorder().done(); }, 180s)) << run.log("sim");
  run.wait([&] { return run.recorder().planner_caught_up(); }, 10s);  // else the comparison says what is missing
  for (int i = 0; i < 100; ++i) run.recorder().poll(), std::this_thread::sleep_for(2ms);
  return run.recorder().result(planner, seed);
}

TEST(Services, ALockstepRunRepeatsTheInProcessEpisode) {
  const std::uint64_t seed = 11;
  const Config config = config_with_seed(seed);
  ServiceRun run("lockstep", config);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  run.start_all("gibson-small:1", seed, "coscan");
  const episode::EpisodeResult dds = final_result(run, "coscan", seed);
  expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));
}

/// The seeded coscan run on gibson-small:1 across two hosts: the simulator
/// on host 0 (where this test's recorder is), the mapping service and the
/// planner on host 1.
void start_across_hosts(ServiceRun& run, const testing::TwoHosts& hosts, std::uint64_t seed) {
  std::vector<std::string> on_b = hosts.on(1);
  on_b.insert(on_b.begin(), testing::TwoHosts::ip_program());
  run.start("mapping", "comap-mapping", {}, on_b);
  run.start("planner", "comap-planner", {"--planner", "coscan", "--seed", std::to_string(seed)}, on_b);
  run.start("sim", "comap-sim", {"--scene", "gibson-small:1", "--seed", std::to_string(seed)});
}

// The simulator (and this test's recorder) on one host, the mapping service
// and the planner on another: two network namespaces joined by a veth pair,
// every participant on deploy/profiles/lan.xml. The lockstep run still
// repeats the in-process episode, and the depth frames crossed the link.
TEST(Services, ALockstepRunAcrossTwoHostsRepeatsTheInProcessEpisode) {
  std::string why_not;
  const auto hosts = testing::TwoHosts::create(why_not);
  if (!hosts) GTEST_SKIP() << "cannot make two hosts here: " << why_not;
  ASSERT_TRUE(hosts->enter(0)) << "cannot enter " << hosts->name(0);
  ::setenv("COMAP_DDS_PROFILE", COMAP_LAN_PROFILE, 1);  // this test's participant and every service's
  const std::uint64_t seed = 11;
  const Config config = config_with_seed(seed);
  {
    ServiceRun run("across-hosts", config);
    start_across_hosts(run, *hosts, seed);
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));
    EXPECT_GT(hosts->bytes_sent(0), 5'000'000U) << "the simulator's frames did not cross the link";
    EXPECT_GT(hosts->bytes_sent(1), 100'000U) << "the map and the goals did not cross the link";
  }
  ::unsetenv("COMAP_DDS_PROFILE");
}

/// The three services of a lockstep run, each in a container of the image
/// on `net`, with `env` (KEY=VALUE) in their environment.
void start_in_containers(ServiceRun& run, const testing::ContainerNetwork& net, std::uint64_t seed,
                         const std::vector<std::string>& env = {}) {
  const std::string bin = testing::ContainerNetwork::image_bin();
  auto in = [&](const std::string& service) { return net.runner(service, run.dir().string(), env); };
  run.start("mapping", "comap-mapping", {}, in("mapping"), bin);
  run.start("planner", "comap-planner", {"--planner", "coscan", "--seed", std::to_string(seed)}, in("planner"), bin);
  run.start("sim", "comap-sim", {"--scene", "gibson-small:1", "--seed", std::to_string(seed)}, in("sim"), bin);
}

/// A shell line run when the object goes: teardown that must happen also
/// when the test fails.
struct RunAtExit {
  std::string command;
  ~RunAtExit() { (void)std::system(command.c_str()); }
};

// Each service in a container of its own (comap:latest, which ./dev image
// makes of this build's programs) on a bridge network of the test's own; this
// test's recorder on the host, on the bridge only. The containers read their
// profile from the image (lan.xml: UDP, no shared memory across containers).
TEST(Containers, ALockstepRunWithEachServiceInItsOwnContainerRepeatsTheInProcessEpisode) {
  std::string why_not;
  const auto net = testing::ContainerNetwork::create(why_not);
  if (!net) GTEST_SKIP() << "cannot run comap's image here: " << why_not;
  ::setenv("COMAP_DDS_PROFILE", net->host_profile().c_str(), 1);
  const std::uint64_t seed = 11;
  const Config config = config_with_seed(seed);
  {
    ServiceRun run("containers", config);
    start_in_containers(run, *net, seed);
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));
  }
  ::unsetenv("COMAP_DDS_PROFILE");
}

// The same through the Fast DDS Discovery Server, itself in a container of
// the image (fastdds-tools is in it) at a fixed address: every service and
// the recorder its client (ROS_DISCOVERY_SERVER), so they meet through it
// alone (a client does not announce itself by multicast).
TEST(Containers, ALockstepRunInContainersMeetsThroughTheDiscoveryServerInAContainer) {
  std::string why_not;
  const auto net = testing::ContainerNetwork::create(why_not);
  if (!net) GTEST_SKIP() << "cannot run comap's image here: " << why_not;
  const std::string server = net->address(200) + ":11811";
  ::setenv("COMAP_DDS_PROFILE", net->host_profile().c_str(), 1);
  ::setenv("ROS_DISCOVERY_SERVER", server.c_str(), 1);
  const std::uint64_t seed = 11;
  const Config config = config_with_seed(seed);
  {
    ServiceRun run("containers-ds", config);
    auto runner = net->runner("discovery", run.dir().string(), {}, net->address(200));
    cli::ChildProcess discovery("discovery server", runner.front(),
                                [&] {
                                  std::vector<std::string> a(runner.begin() + 1, runner.end());
                                  a.insert(a.end(), {"fast-discovery-server", "-i", "0", "-l", net->address(200), "-p",
                                                     "11811"});
                                  return a;
                                }(),
                                run.path("discovery.log"));
    start_in_containers(run, *net, seed, {"ROS_DISCOVERY_SERVER=" + server});
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));

    // `comap status` in a container, a super client: through the server it
    // sees the three services; pointed at an address where no server runs,
    // none, though multicast works on the bridge: a client meets through
    // its server alone, so the run above did.
    auto status = [&](const std::string& name, const std::string& at) {
      auto argv = net->runner(name, run.dir().string(), {"ROS_DISCOVERY_SERVER=" + at, "ROS_SUPER_CLIENT=TRUE"});
      argv.insert(argv.end(), {"comap", "status", "--domain", std::to_string(run.domain())});
      cli::ChildProcess st(name, argv.front(), std::vector<std::string>(argv.begin() + 1, argv.end()),
                           run.path(name + ".log"));
      for (const auto until = Clock::now() + 60s; st.running() && Clock::now() < until;) std::this_thread::sleep_for(50ms);
      return std::make_pair(st.exit_code(), run.log(name));
    };
    const auto [found, through_server] = status("status", server);
    EXPECT_EQ(found, 0) << through_server;
    EXPECT_NE(through_server.find("services seen: 3"), std::string::npos) << through_server;
    const auto [lost, no_server] = status("status-elsewhere", net->address(201) + ":11811");
    EXPECT_NE(lost, 0) << "comap status says so when it sees no service: " << no_server;
    EXPECT_NE(no_server.find("services seen: 0"), std::string::npos) << no_server;
    EXPECT_TRUE(discovery.running()) << testing::read_text(run.path("discovery.log"));
  }
  ::unsetenv("ROS_DISCOVERY_SERVER");
  ::unsetenv("COMAP_DDS_PROFILE");
}

// deploy/k8s/comap.yaml played by podman on the test's network, with the
// test's domain in its ConfigMap: a pod per service (the simulator, the
// mapping service and its standby, the planner) runs the manifest's seeded
// lockstep episode, which equals the in-process one.
TEST(Containers, TheKubernetesManifestsPlayedByPodmanRunTheFleetsEpisode) {
  std::string why_not;
  const auto net = testing::ContainerNetwork::create(why_not);
  if (!net) GTEST_SKIP() << "cannot run comap's image here: " << why_not;
  ::setenv("COMAP_DDS_PROFILE", net->host_profile().c_str(), 1);
  std::string manifest = testing::read_text(fs::path(COMAP_SOURCE_DIR) / "deploy" / "k8s" / "comap.yaml");
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"COMAP_SCENE", "gibson-small:1"}, {"COMAP_SEED", "11"}, {"COMAP_PLANNER", "coscan"}})
    ASSERT_NE(manifest.find(key + ": \"" + value + "\""), std::string::npos) << "the manifest's " << key;
  const std::uint64_t seed = 11;
  {
    ServiceRun run("kube", config_with_seed(seed));
    const std::string domain_line = "COMAP_DOMAIN: \"7\"";
    const auto at = manifest.find(domain_line);
    ASSERT_NE(at, std::string::npos) << "the manifest's domain";
    manifest.replace(at, domain_line.size(), "COMAP_DOMAIN: \"" + std::to_string(run.domain()) + "\"");
    const std::string played = run.path("comap.yaml");
    std::ofstream(played) << manifest;
    const std::string podman = testing::ContainerNetwork::podman();
    const RunAtExit down{podman + " kube down " + played + " >/dev/null 2>&1; " + podman +
                         " volume rm -f comap-config >/dev/null 2>&1"};  // the ConfigMap's volume outlives `kube down` in podman 4.3
    const std::string play = podman + " kube play --network " + net->name() + " " + played + " > " +
                             run.path("play.log") + " 2>&1";
    ASSERT_EQ(std::system(play.c_str()), 0) << testing::read_text(run.path("play.log"));
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    Config expected = config_with_seed(seed);
    expected.episode.robots = 3;  // the manifest's comap-config
    expect_same_run(dds, in_process(expected, "gibson-small:1", "coscan"));

    // The liveness probes (comap status --expect SERVICE): healthy while the
    // services run; the same probe for a service that is not there fails.
    // (Podman 4.3 names a Deployment's container DEPLOYMENT-pod-0-CONTAINER.)
    for (const char* c : {"comap-sim-pod-0-sim", "comap-mapping-pod-0-mapping",
                          "comap-mapping-standby-pod-0-mapping-standby", "comap-planner-pod-0-planner"}) {
      const std::string probe = podman + " healthcheck run " + c + " > " + run.path("probe.log") + " 2>&1";
      EXPECT_EQ(std::system(probe.c_str()), 0) << c << ": " << testing::read_text(run.path("probe.log"));
    }
    const std::string absent = podman + " exec comap-sim-pod-0-sim comap status --wait 2 --expect trainer > " +
                               run.path("probe.log") + " 2>&1";
    EXPECT_NE(std::system(absent.c_str()), 0);
    EXPECT_NE(testing::read_text(run.path("probe.log")).find("no live service 'trainer'"), std::string::npos)
        << testing::read_text(run.path("probe.log"));
  }
  ::unsetenv("COMAP_DDS_PROFILE");
}

// deploy/k8s/discovery-server.yaml and comap.yaml with the ConfigMap's
// ROS_DISCOVERY_SERVER line in force: the server's pod at a fixed address
// (podman has no Services: --ip stands in for the Service's name), every
// service pod its client, so they meet through it alone (a client does not
// announce itself by multicast). `comap status` in the simulator's pod, a
// super client through the server, sees the four services and the episode
// end as the in-process one does, watched from inside the pods.
TEST(Containers, TheKubernetesManifestsRunTheFleetThroughTheDiscoveryServersPod) {
  std::string why_not;
  const auto net = testing::ContainerNetwork::create(why_not);
  if (!net) GTEST_SKIP() << "cannot run comap's image here: " << why_not;
  const std::string server = net->address(200) + ":11811";
  const fs::path k8s = fs::path(COMAP_SOURCE_DIR) / "deploy" / "k8s";
  std::string manifest = testing::read_text(k8s / "comap.yaml");
  const std::string commented = "  # ROS_DISCOVERY_SERVER: \"comap-discovery:11811\"";
  ASSERT_NE(manifest.find(commented), std::string::npos) << "the manifest's Discovery Server line";
  manifest.replace(manifest.find(commented), commented.size(), "  ROS_DISCOVERY_SERVER: \"" + server + "\"");
  const auto lease = lease_domain();
  const std::string domain_line = "COMAP_DOMAIN: \"7\"";
  ASSERT_NE(manifest.find(domain_line), std::string::npos) << "the manifest's domain";
  manifest.replace(manifest.find(domain_line), domain_line.size(),
                   "COMAP_DOMAIN: \"" + std::to_string(lease.domain()) + "\"");
  const fs::path dir = fs::temp_directory_path() / ("comap-kube-ds-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string played = (dir / "comap.yaml").string();
  std::ofstream(played) << manifest;
  const std::string podman = testing::ContainerNetwork::podman();
  const std::string discovery = (k8s / "discovery-server.yaml").string();
  const RunAtExit down{podman + " kube down " + played + " >/dev/null 2>&1; " + podman + " kube down " + discovery +
                       " >/dev/null 2>&1; " + podman + " volume rm -f comap-config >/dev/null 2>&1; rm -rf " +
                       dir.string()};
  const std::string play_server = podman + " kube play --network " + net->name() + " --ip " + net->address(200) +
                                  " " + discovery + " > " + (dir / "play-ds.log").string() + " 2>&1";
  ASSERT_EQ(std::system(play_server.c_str()), 0) << testing::read_text(dir / "play-ds.log");
  const std::string play = podman + " kube play --network " + net->name() + " " + played + " > " +
                           (dir / "play.log").string() + " 2>&1";
  ASSERT_EQ(std::system(play.c_str()), 0) << testing::read_text(dir / "play.log");

  Config expected = config_with_seed(11);
  expected.episode.robots = 3;  // the manifest's comap-config
  const episode::EpisodeResult local = in_process(expected, "gibson-small:1", "coscan");
  const std::string status = podman + " exec -e ROS_SUPER_CLIENT=TRUE comap-sim-pod-0-sim comap status > " +
                             (dir / "status.log").string() + " 2>&1";
  std::string said;
  for (const auto until = Clock::now() + 120s; Clock::now() < until; std::this_thread::sleep_for(1s)) {
    (void)std::system(status.c_str());
    said = testing::read_text(dir / "status.log");
    if (said.find(", done: ") != std::string::npos) break;
  }
  EXPECT_NE(said.find("services seen: 4"), std::string::npos) << said;
  char end[160];
  std::snprintf(end, sizeof end, "step %d of 5000, coverage %.1f %%", local.steps, local.coverage_pct);
  EXPECT_NE(said.find(end), std::string::npos) << "expected '" << end << "' in:\n" << said;
  EXPECT_NE(said.find("done: " + local.terminated_by), std::string::npos) << said;
}

/// A tiny training run's config: 3 updates of 3 short episodes on two small
/// scenes (as the training service's tests).
const char* const kTinyTrainingYaml =
    "seed: 5\ntraining:\n  scenes: \"gibson-small:1,gibson-small:2\"\n  environments: 3\n  max_steps: 50\n"
    "  epochs: 1\n  minibatches: 2\n  torch_threads: 1\n  updates: 3\n  checkpoint_every: 1\n";

/// Waits (at most `limit`) for the learner's container to exit; its exit
/// code (-1: still running) and its log. The learner publishes its last
/// train/status and leaves: a follower that had not matched it yet would
/// miss that, so the container's own end is what the tests wait for.
std::pair<int, std::string> learner_end(const std::string& container, const fs::path& scratch,
                                        std::chrono::seconds limit) {
  const std::string podman = testing::ContainerNetwork::podman();
  const std::string wait = "timeout " + std::to_string(limit.count()) + " " + podman + " wait " + container + " > " +
                           (scratch / "exit.txt").string() + " 2>&1";
  const int waited = std::system(wait.c_str());
  const std::string logs = podman + " logs " + container + " > " + (scratch / "learner.log").string() + " 2>&1";
  (void)std::system(logs.c_str());
  const int code = waited == 0 ? std::atoi(testing::read_text(scratch / "exit.txt").c_str()) : -1;
  return {code, testing::read_text(scratch / "learner.log")};
}

/// The files of a finished run in the podman volume `volume`, under `run`.
void expect_run_on_volume(const std::string& volume, const std::string& run, const fs::path& scratch) {
  const std::string inspect = std::string(testing::ContainerNetwork::podman()) + " volume inspect --format '{{.Mountpoint}}' " +
                              volume + " > " + (scratch / "volume.txt").string();
  ASSERT_EQ(std::system(inspect.c_str()), 0);
  std::string mount = testing::read_text(scratch / "volume.txt");
  mount.erase(mount.find_last_not_of(" \n") + 1);
  for (const char* file : {"model.pt", "checkpoint.pt", "log.csv"})
    EXPECT_TRUE(fs::exists(fs::path(mount) / run / file)) << file << " is not on the volume " << volume << " (" << mount << ")";
  const auto rows = plot::read_learning_log((fs::path(mount) / run / "log.csv").string()).rows;
  EXPECT_EQ(rows.size(), 3U) << "updates in the run's learning log";
}

// deploy/k8s/training.yaml played by podman with a tiny run in its
// ConfigMap (3 updates of 3 short episodes on two small scenes): the
// learner's pod and the workers' pods train it to its end over DDS (the
// learner exits 0 saying so), and the run's directory is on the volume: its
// model, checkpoint and a learning log of 3 updates.
TEST(Containers, TheTrainingManifestRunsALearnerAndAWorkerToTheRunsEnd) {
  std::string why_not;
  const auto net = testing::ContainerNetwork::create(why_not);
  if (!net) GTEST_SKIP() << "cannot run comap's image here: " << why_not;
  const auto lease = lease_domain();
  std::string manifest = testing::read_text(fs::path(COMAP_SOURCE_DIR) / "deploy" / "k8s" / "training.yaml");
  const std::string domain_line = "COMAP_DOMAIN: \"7\"", config_lines = "    training:\n      updates: 1000\n";
  ASSERT_NE(manifest.find(domain_line), std::string::npos) << "the manifest's domain";
  ASSERT_NE(manifest.find(config_lines), std::string::npos) << "the manifest's config";
  manifest.replace(manifest.find(domain_line), domain_line.size(),
                   "COMAP_DOMAIN: \"" + std::to_string(lease.domain()) + "\"");
  std::string tiny;  // the tiny run's config, indented into the ConfigMap's block
  std::istringstream lines(kTinyTrainingYaml);
  for (std::string line; std::getline(lines, line);) tiny += "    " + line + "\n";
  manifest.replace(manifest.find(config_lines), config_lines.size(), tiny);
  const fs::path dir = fs::temp_directory_path() / ("comap-kube-training-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string played = (dir / "training.yaml").string();
  std::ofstream(played) << manifest;
  const std::string podman = testing::ContainerNetwork::podman();
  const RunAtExit down{podman + " kube down " + played + " >/dev/null 2>&1; " + podman +
                       " volume rm -f comap-training-config comap-training-runs >/dev/null 2>&1; rm -rf " +
                       dir.string()};
  const std::string play = podman + " kube play --network " + net->name() + " " + played + " > " +
                           (dir / "play.log").string() + " 2>&1";
  ASSERT_EQ(std::system(play.c_str()), 0) << testing::read_text(dir / "play.log");
  const auto [code, log] = learner_end("comap-trainer-trainer", dir, 300s);
  EXPECT_EQ(code, 0) << log;
  EXPECT_NE(log.find("update 3/3"), std::string::npos) << log;
  EXPECT_NE(log.find("3 updates done; checkpoint, model.pt and logs in /var/lib/comap/runs/neural"), std::string::npos)
      << log;
  EXPECT_NE(log.find("round 1: 3 episodes to "), std::string::npos) << "no worker took a round:\n" << log;
  expect_run_on_volume("comap-training-runs", "neural", dir);
}

// deploy/compose.training.yaml brought up by podman-compose with the tiny
// run's config: the learner and its two workers train it to its end over
// DDS, both workers from the first round on, and the run is on the
// project's volume.
TEST(Containers, TheTrainingComposeFileRunsALearnerAndTwoWorkersToTheRunsEnd) {
  std::string why_not;
  const auto net = testing::ContainerNetwork::create(why_not);
  if (!net) GTEST_SKIP() << "cannot run comap's image here: " << why_not;
  const std::string compose = "/usr/bin/podman-compose";
  if (!fs::exists(compose)) GTEST_SKIP() << "no " << compose << " (./dev installs podman-compose)";
  const auto lease = lease_domain();
  const fs::path dir = fs::temp_directory_path() / ("comap-compose-training-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "config.yaml") << kTinyTrainingYaml;
  const std::string volume = net->name() + "-runs";
  const std::string file = std::string(COMAP_SOURCE_DIR) + "/deploy/compose.training.yaml";
  const std::string project = net->name() + "-training";
  const std::string env = "COMAP_NETWORK=" + net->name() + " COMAP_DOMAIN=" + std::to_string(lease.domain()) +
                          " COMAP_TRAINING_CONFIG=" + (dir / "config.yaml").string() + " COMAP_TRAINING_VOLUME=" + volume;
  const RunAtExit down{env + " " + compose + " -f " + file + " -p " + project + " down >/dev/null 2>&1; " +
                       testing::ContainerNetwork::podman() + " volume rm -f " + volume + " >/dev/null 2>&1; rm -rf " +
                       dir.string()};
  const std::string up = env + " " + compose + " -f " + file + " -p " + project + " up -d > " +
                         (dir / "up.log").string() + " 2>&1";
  ASSERT_EQ(std::system(up.c_str()), 0) << testing::read_text(dir / "up.log");
  const auto [code, log] = learner_end(project + "_trainer_1", dir, 300s);  // podman-compose 1.0's name
  EXPECT_EQ(code, 0) << log;
  EXPECT_NE(log.find("3 updates done"), std::string::npos) << log;
  // The learner waits for two workers (COMAP_MIN_WORKERS' default): both had the first round.
  EXPECT_NE(log.find("round 1: 3 episodes to 2 worker(s) (1, 2)"), std::string::npos) << log;
  expect_run_on_volume(volume, "neural", dir);
  // The workers' healthchecks (comap status --expect worker-N) pass while they run.
  for (const char* worker : {"worker-1", "worker-2"}) {
    const std::string probe = std::string(testing::ContainerNetwork::podman()) + " healthcheck run " + project + "_" + worker +
                              "_1 > " + (dir / "probe.log").string() + " 2>&1";
    EXPECT_EQ(std::system(probe.c_str()), 0) << worker << ": " << testing::read_text(dir / "probe.log");
  }
}

// deploy/compose.yaml brought up by podman-compose on the test's network
// (COMAP_NETWORK) and domain (COMAP_DOMAIN): the four services run its seeded
// lockstep episode, which equals the in-process one.
TEST(Containers, TheComposeFileRunsTheFleetsEpisode) {
  std::string why_not;
  const auto net = testing::ContainerNetwork::create(why_not);
  if (!net) GTEST_SKIP() << "cannot run comap's image here: " << why_not;
  const std::string compose = "/usr/bin/podman-compose";
  if (!fs::exists(compose)) GTEST_SKIP() << "no " << compose << " (./dev installs podman-compose)";
  ::setenv("COMAP_DDS_PROFILE", net->host_profile().c_str(), 1);
  const std::uint64_t seed = 11;
  {
    ServiceRun run("compose", config_with_seed(seed));
    ::setenv("COMAP_NETWORK", net->name().c_str(), 1);
    ::setenv("COMAP_DOMAIN", std::to_string(run.domain()).c_str(), 1);
    const std::string file = std::string(COMAP_SOURCE_DIR) + "/deploy/compose.yaml";
    const std::string project = net->name();
    const RunAtExit down{compose + " -f " + file + " -p " + project + " down >/dev/null 2>&1"};
    const std::string up = compose + " -f " + file + " -p " + project + " up -d > " + run.path("up.log") + " 2>&1";
    ASSERT_EQ(std::system(up.c_str()), 0) << testing::read_text(run.path("up.log"));
    ::unsetenv("COMAP_DOMAIN");
    ::unsetenv("COMAP_NETWORK");
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    expect_same_run(dds, in_process(config_with_seed(seed), "gibson-small:1", "coscan"));
    if (::testing::Test::HasFailure())  // what the containers said, before `down` removes them
      for (const char* service : {"sim", "mapping", "planner"}) {
        const std::string logs = std::string(testing::ContainerNetwork::podman()) + " logs " + project + "_" +
                                 service + "_1 > " + run.path(std::string(service) + "-container.log") + " 2>&1";
        (void)std::system(logs.c_str());
        ADD_FAILURE() << service << "'s container said:\n"
                      << testing::read_text(run.path(std::string(service) + "-container.log"));
      }
    // Each service's healthcheck (comap status --expect NAME) passes.
    for (const char* service : {"sim", "mapping", "mapping-standby", "planner"}) {
      const std::string probe = testing::ContainerNetwork::podman() + std::string(" healthcheck run ") + project + "_" +
                                service + "_1 > " + run.path("probe.log") + " 2>&1";
      EXPECT_EQ(std::system(probe.c_str()), 0) << service << ": " << testing::read_text(run.path("probe.log"));
    }
  }
  ::unsetenv("COMAP_DDS_PROFILE");
}

// The same on a network without multicast: the hosts meet through the Fast
// DDS Discovery Server (fast-discovery-server, fastdds-tools) on host 0,
// every participant its client by ROS_DISCOVERY_SERVER. `comap status` on
// host 1 as a super client (ROS_SUPER_CLIENT) sees the three services.
TEST(Services, ALockstepRunAcrossTwoHostsWithoutMulticastMeetsThroughTheDiscoveryServer) {
  std::string why_not;
  const auto hosts = testing::TwoHosts::create(why_not, /*multicast=*/false);
  if (!hosts) GTEST_SKIP() << "cannot make two hosts here: " << why_not;
  const std::string server_program = "/usr/bin/fast-discovery-server";
  if (!fs::exists(server_program)) GTEST_SKIP() << "no " << server_program << " (fastdds-tools; ./dev installs it)";
  ASSERT_TRUE(hosts->enter(0)) << "cannot enter " << hosts->name(0);
  const std::string server = hosts->address(0) + ":11811";
  ::setenv("COMAP_DDS_PROFILE", COMAP_LAN_PROFILE, 1);
  ::setenv("ROS_DISCOVERY_SERVER", server.c_str(), 1);
  const std::uint64_t seed = 11;
  const Config config = config_with_seed(seed);
  {
    const fs::path log = fs::temp_directory_path() / ("comap-discovery-server-" + std::to_string(::getpid()) + ".log");
    cli::ChildProcess discovery("discovery server", server_program, {"-i", "0", "-l", hosts->address(0), "-p", "11811"},
                                log.string());
    ServiceRun run("discovery-server", config);
    start_across_hosts(run, *hosts, seed);
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));

    std::vector<std::string> status = hosts->on(1);  // on host 1, as the mapping service and the planner
    status.insert(status.begin(), testing::TwoHosts::ip_program());
    status.insert(status.end(), {"env", "ROS_SUPER_CLIENT=TRUE", std::string(COMAP_BIN_DIR) + "/comap", "status",
                                 "--domain", std::to_string(run.domain())});
    const fs::path status_log = fs::temp_directory_path() / ("comap-ds-status-" + std::to_string(::getpid()) + ".log");
    cli::ChildProcess st("comap status", status.front(), std::vector<std::string>(status.begin() + 1, status.end()),
                         status_log.string());
    for (const auto until = Clock::now() + 60s; st.running() && Clock::now() < until;) std::this_thread::sleep_for(50ms);
    const std::string said = testing::read_text(status_log);
    EXPECT_EQ(st.exit_code(), 0) << said;
    EXPECT_NE(said.find("services seen: 3"), std::string::npos) << said;
    EXPECT_TRUE(discovery.running()) << testing::read_text(log);
    fs::remove(status_log);
    fs::remove(log);
  }
  ::unsetenv("ROS_DISCOVERY_SERVER");
  ::unsetenv("COMAP_DDS_PROFILE");
}

TEST(Services, AMappingServiceKilledAndRestartedLosesNothingOfTheMap) {
  // No standby: the restarted service picks up from its state file (the
  // snapshot of step 25 or 50) and the frames the simulator kept since; the
  // simulator waits for it (lockstep), so the run is the in-process one.
  const std::uint64_t seed = 12;
  const Config config = config_with_seed(seed);
  ServiceRun run("mapping-restart", config);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  const std::vector<std::string> mapping_args = {"--state", run.path("mapping.state")};
  run.start("mapping", "comap-mapping", mapping_args);
  run.start("planner", "comap-planner", {"--planner", "coscan", "--seed", std::to_string(seed)});
  run.start("sim", "comap-sim", {"--scene", "gibson-small:1", "--seed", std::to_string(seed), "--lockstep-timeout", "30"});
  ASSERT_TRUE(run.wait([&] { return run.step() >= 40; }, 120s));
  run.crash("mapping");
  const int killed_at = run.step();
  std::this_thread::sleep_for(1500ms);
  run.start("mapping", "comap-mapping", mapping_args);
  const episode::EpisodeResult dds = final_result(run, "coscan", seed);
  EXPECT_GT(dds.steps, killed_at + 10) << "the run ended before the restart mattered";
  EXPECT_NE(run.log("mapping").find("restored the map of step"), std::string::npos) << run.log("mapping");
  expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));
}

TEST(Services, ALockstepRunOnA54By59MetreOfficeRepeatsTheInProcessEpisode) {
  // A map larger than the paper's and not square: its size reaches the
  // services in sim/episode's GridFrame, its tiles in map/updates.
  const std::uint64_t seed = 13;
  const Config config = config_with_seed(seed);
  ServiceRun run("office", config);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  const std::string yaml = sim::testing::write_office_plan(run.path("office"));
  run.start_all(yaml, seed, "coscan", {"--max-steps", "150"});
  const episode::EpisodeResult dds = final_result(run, "coscan", seed);
  episode::EpisodeOptions o;
  o.config = config;
  o.global_planner = "coscan";
  o.max_steps = 150;
  episode::Episode local(sim::resolve_scene(yaml, config).build(), o);
  expect_same_run(dds, local.run());
  ASSERT_NE(run.recorder().map(), nullptr);
  EXPECT_EQ(run.recorder().map()->geometry(), local.scene().grid);
  EXPECT_GT(local.scene().grid.width, 540);
  EXPECT_TRUE(*run.recorder().map() == local.map()) << "the map over DDS differs from the in-process one";
}

TEST(MapOnTheWire, A550By600MapCrossesGridFrameAndASerialisedSnapshot) {
  OccupancyMap map(GridGeometry{550, 600, 0.1, {-1.0, -1.5}});
  Rng rng(7);
  for (int y = 0; y < 600; ++y)
    for (int x = 0; x < 550; ++x)
      if (x > 40 && y > 60) map.set({x, y}, rng.uniform() < 0.1 ? CellState::kOccupied : CellState::kFree);
  const auto frame = dds::from_msg(dds::to_msg(map.geometry()), "test");
  ASSERT_TRUE(frame) << frame.error().message;
  EXPECT_EQ(*frame, map.geometry());

  const msg::MapSnapshot sent = dds::to_msg(encode_snapshot(map), 4);
  msg::MapSnapshotPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<msg::MapSnapshot*>(&sent))());
  ASSERT_TRUE(type.serialize(const_cast<msg::MapSnapshot*>(&sent), &payload));
  msg::MapSnapshot received;
  ASSERT_TRUE(type.deserialize(&payload, &received));
  const auto snapshot = dds::from_msg(received);
  ASSERT_TRUE(snapshot) << snapshot.error().message;
  const auto decoded = decode_snapshot(*snapshot);
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_TRUE(*decoded == map);
}

/// Sends a fleet request and waits for its reply.
template <class PubSub>
msg::FleetReply fleet_request(dds::Participant& p, const char* topic, typename PubSub::type request,
                              const std::string& id) {
  dds::Writer<PubSub> writer(p, topic, t::stream());
  dds::Reader<msg::FleetReplyPubSubType> replies(p, t::kFleetReply, t::stream());
  EXPECT_TRUE(writer.wait_for_readers(1, 10s));
  std::this_thread::sleep_for(200ms);  // the reply reader's match, on the sim's side
  request.request_id(id);
  writer.write(request);
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline)
    if (auto r = replies.take(100ms); r && r->request_id() == id) return *r;
  ADD_FAILURE() << "no reply to " << id;
  return {};
}

TEST(Services, RobotsJoinAndLeaveMidRun) {
  const std::uint64_t seed = 4;
  ServiceRun run("fleet", config_with_seed(seed), true);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  dds::Reader<msg::GoalAssignmentPubSubType> goals(run.participant(), t::kGoals,
                                                  t::in(t::state_stream(), t::kEveryRobot));
  run.start_all("gibson-large:1", seed, "greedy", {"--max-steps", "400"});
  ASSERT_TRUE(run.wait([&] { return run.step() >= 20; }, 60s));

  msg::SpawnRequest add;
  add.robot_id("newcomer");
  add.near_robot_id("robot_0");
  const auto joined = fleet_request<msg::SpawnRequestPubSubType>(run.participant(), t::kSpawn, add, "add-1");
  ASSERT_TRUE(joined.ok()) << joined.error();
  EXPECT_EQ(joined.robot_id(), "newcomer");
  const int join_step = run.step();

  // The same id again, and a robot that does not exist: refused, with why.
  const auto twice = fleet_request<msg::SpawnRequestPubSubType>(run.participant(), t::kSpawn, add, "add-2");
  EXPECT_FALSE(twice.ok());
  EXPECT_NE(twice.error().find("newcomer"), std::string::npos) << twice.error();
  msg::RemoveRequest ghost;
  ghost.robot_id("ghost");
  const auto no_ghost = fleet_request<msg::RemoveRequestPubSubType>(run.participant(), t::kRemove, ghost, "rm-0");
  EXPECT_FALSE(no_ghost.ok());

  // The newcomer gets a goal in the next planning cycle.
  std::optional<int> goal_step;
  ASSERT_TRUE(run.wait(
      [&] {
        while (auto g = goals.take())
          if (g->robot_id() == "newcomer" && g->has_goal()) goal_step = static_cast<int>(g->step());
        return goal_step.has_value();
      },
      30s));
  EXPECT_LE(*goal_step - join_step, 25 + 2);

  // A robot leaves: its poses stop, and its goal goes to the others.
  msg::RemoveRequest leave;
  leave.robot_id("robot_1");
  const auto left = fleet_request<msg::RemoveRequestPubSubType>(run.participant(), t::kRemove, leave, "rm-1");
  ASSERT_TRUE(left.ok()) << left.error();
  const int leave_step = run.step();
  ASSERT_TRUE(run.wait([&] { return run.recorder().done(); }, 120s));
  const auto r = run.recorder().result("greedy", seed);
  EXPECT_EQ(r.robots, 4);
  for (const auto& rec : r.robot_records) {
    if (rec.id.str() == "newcomer") {
      EXPECT_GE(rec.joined_step, join_step - 2);
    }
    if (rec.id.str() == "robot_1") {
      EXPECT_GE(rec.left_step, 0);
      EXPECT_LE(rec.left_step, leave_step + 10);  // the recorder's step lags the simulator's a little
    }
  }
}

TEST(Services, ARobotWhoseProcessIsKilledIsLostAndItsGoalGoesToTheOthers) {
  const std::uint64_t seed = 5;
  ServiceRun run("robot-crash", config_with_seed(seed), true);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  dds::Reader<msg::GoalAssignmentPubSubType> goals(run.participant(), t::kGoals,
                                                  t::in(t::state_stream(), t::kEveryRobot));
  dds::Reader<msg::SimTickPubSubType> ticks(run.participant(), t::kClock, t::steps());
  dds::Reader<msg::PlannerStatusPubSubType> decisions(run.participant(), t::kPlannerStatus, t::steps());
  run.start_all("gibson-large:1", seed, "greedy", {"--robots", "2", "--max-steps", "600"});
  ASSERT_TRUE(run.wait([&] { return run.step() >= 10; }, 60s));

  // A robot with a process of its own joins, and gets a goal.
  run.start("scout", "comap-robot", {"--id", "scout"});
  std::optional<msg::GoalAssignment> scout_goal;
  ASSERT_TRUE(run.wait(
      [&] {
        while (auto g = goals.take())
          if (g->robot_id() == "scout" && g->has_goal()) scout_goal = *g;
        return scout_goal.has_value();
      },
      30s));

  // kill -9: its liveliness lapses, the simulator drops the body, the next
  // tick lists the others only, and the planner plans again for them.
  run.crash("scout");
  std::optional<int> dropped_at;
  ASSERT_TRUE(run.wait(
      [&] {
        while (auto t = ticks.take()) {
          const auto& alive = t->robots_alive();
          if (!dropped_at && t->step() > scout_goal->step() &&
              std::find(alive.begin(), alive.end(), "scout") == alive.end())
            dropped_at = static_cast<int>(t->step());
        }
        return dropped_at.has_value();
      },
      20s))
      << "the simulator kept the killed robot";
  std::optional<int> replanned_at;
  std::set<int> decided;  // the steps the planner decided (in real time it skips ticks when busy)
  ASSERT_TRUE(run.wait(
      [&] {
        while (auto d = decisions.take()) decided.insert(static_cast<int>(d->step()));
        while (auto g = goals.take())
          if (g->robot_id() != "scout" && static_cast<int>(g->step()) >= *dropped_at &&
              g->cycle() > scout_goal->cycle() && (!replanned_at || static_cast<int>(g->step()) < *replanned_at))
            replanned_at = static_cast<int>(g->step());
        // (plan/status of a decision comes after its goals)
        return replanned_at.has_value() && decided.lower_bound(*replanned_at) != decided.end();
      },
      20s));
  // Its goal is free at once: the first decision on a tick without it plans again.
  const auto first_decision = decided.lower_bound(*dropped_at);
  EXPECT_EQ(*replanned_at, *first_decision) << "dropped at step " << *dropped_at;
  EXPECT_NE(run.log("sim").find("robot 'scout' lost"), std::string::npos) << run.log("sim");

  ASSERT_TRUE(run.wait([&] { return run.recorder().done(); }, 120s));
  const auto r = run.recorder().result("greedy", seed);
  EXPECT_EQ(r.robots, 3);
  for (const auto& rec : r.robot_records) {
    if (rec.id.str() == "scout") {
      EXPECT_GE(rec.left_step, 0);
    }
  }
}

// A robot process that claims an id the simulator already owns is refused
// with the reason and exits; the simulator's robot goes on as it was.
TEST(Services, ARobotProcessClaimingARobotsIdIsRefusedAndThatRobotGoesOn) {
  const std::uint64_t seed = 5;
  ServiceRun run("robot-twin", config_with_seed(seed), true);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  dds::Reader<msg::SimTickPubSubType> ticks(run.participant(), t::kClock, t::steps());
  run.start_all("gibson-large:1", seed, "greedy", {"--robots", "2", "--max-steps", "100000"});
  ASSERT_TRUE(run.wait([&] { return run.step() >= 10; }, 60s));
  const std::string log = run.path("twin.log");
  cli::ChildProcess twin("twin", std::string(COMAP_BIN_DIR) + "/comap-robot",
                         {"--domain", std::to_string(run.domain()), "--id", "robot_0"}, log);
  ASSERT_TRUE(run.wait([&] { return !twin.running(); }, 30s)) << "the twin was not refused";
  EXPECT_EQ(twin.exit_code(), 1);
  const std::string text = testing::read_text(log);
  EXPECT_NE(text.find("the simulator refused robot 'robot_0': robot 'robot_0' is already in the fleet"), std::string::npos)
      << text;
  const int after = run.step();
  std::optional<msg::SimTick> last;
  ASSERT_TRUE(run.wait(
      [&] {
        while (auto t = ticks.take()) last = *t;
        return last && static_cast<int>(last->step()) >= after + 20;
      },
      60s));
  EXPECT_EQ(last->robots_alive(), std::vector<std::string>({"robot_0", "robot_1"}));
  EXPECT_TRUE(run.child("sim").running());
}

TEST(Services, APlannerKilledMidRunIsRestartedAndTheRunCompletes) {
  const std::uint64_t seed = 6;
  ServiceRun run("planner-crash", config_with_seed(seed));
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  run.start_all("gibson-middle:1", seed, "coscan", {"--lockstep-timeout", "0.5"});
  ASSERT_TRUE(run.wait([&] { return run.step() >= 40; }, 120s));
  run.crash("planner");
  const int killed_at = run.step();
  std::this_thread::sleep_for(1500ms);
  run.start("planner", "comap-planner", {"--planner", "coscan", "--seed", std::to_string(seed)});
  ASSERT_TRUE(run.wait([&] { return run.recorder().done(); }, 300s)) << run.log("sim");
  const auto& st = *run.recorder().status();
  EXPECT_EQ(st.reason(), "no_reachable_frontier");
  EXPECT_GT(static_cast<int>(st.step()), killed_at);
  EXPECT_GE(st.coverage_pct(), 95.0);
  // The new planner began from the map it was given, not from nothing.
  EXPECT_NE(run.log("planner").find("episode 0 on gibson-middle:1"), std::string::npos);
}

TEST(Services, AHotStandbyMapperTakesOverWhenThePrimaryIsKilled) {
  const std::uint64_t seed = 8;
  ServiceRun run("standby", config_with_seed(seed));
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  run.start("mapping", "comap-mapping", {"--strength", "100"});
  run.start("standby", "comap-mapping", {"--strength", "50", "--name", "mapping-standby"});
  run.start("planner", "comap-planner", {"--planner", "coscan", "--seed", std::to_string(seed)});
  run.start("sim", "comap-sim", {"--scene", "gibson-middle:1", "--seed", std::to_string(seed), "--lockstep-timeout", "0.5"});
  ASSERT_TRUE(run.wait([&] { return run.step() >= 60; }, 120s));
  const double before = run.recorder().status()->explored_m2();
  run.crash("mapping");
  ASSERT_TRUE(run.wait([&] { return run.recorder().done(); }, 300s)) << run.log("sim");
  const auto& st = *run.recorder().status();
  EXPECT_EQ(st.reason(), "no_reachable_frontier");
  EXPECT_GE(st.explored_m2(), before);
  EXPECT_GE(st.coverage_pct(), 95.0);
  // The recorder's map is the standby's: it holds everything explored before the kill too.
  ASSERT_NE(run.recorder().map(), nullptr);
  EXPECT_TRUE(run.child("standby").running());
}

/// The services' health samples, by service name.
std::map<std::string, msg::ServiceHealth> health_of(dds::Reader<msg::ServiceHealthPubSubType>& r) {
  std::map<std::string, msg::ServiceHealth> out;
  while (auto s = r.take()) out[s->service()] = *s;
  return out;
}

TEST(Services, MalformedMessagesAreRejectedCountedAndTheServicesKeepServing) {
  const std::uint64_t seed = 3;
  ServiceRun run("bad-input", config_with_seed(seed), true);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  dds::Reader<msg::ServiceHealthPubSubType> health(run.participant(), t::kHealth, t::presence());
  // The planner takes poses only while an episode goes on: bad samples that
  // arrive as the run ends stay unread. So the writers exist (and match)
  // before the run is far along, and the horizon lies well after the samples
  // (with writers made at step 10 and 120 steps, the planner counted 0 or 2
  // of its 3 in 2 of 3 runs).
  dds::Writer<msg::DepthFramePubSubType> depth(run.participant(), t::kDepth, t::sensors(false));
  dds::Writer<msg::RobotPosePubSubType> poses(run.participant(), t::kPose, t::poses(false));
  // (in robot_0's partition: the simulator reads every robot's, and a
  // sample's robot is its robot_id, whatever partition it came in)
  dds::Writer<msg::ActionCommandPubSubType> actions(run.participant(), t::kActions,
                                                    t::in(t::steps(), t::robot_partition("robot_0")));
  run.start_all("gibson-middle:1", seed, "greedy", {"--max-steps", "400"});
  ASSERT_TRUE(depth.wait_for_readers(1, 30s));
  ASSERT_TRUE(poses.wait_for_readers(2, 30s));  // the planner and the recorder
  ASSERT_TRUE(actions.wait_for_readers(1, 30s));
  ASSERT_TRUE(run.wait([&] { return run.step() >= 10; }, 60s));
  msg::DepthFrame nan_pose;
  nan_pose.robot_id("robot_0");
  nan_pose.step(static_cast<std::uint32_t>(run.step() + 1));
  nan_pose.pose().x(std::nan(""));
  nan_pose.intrinsics().width(96), nan_pose.intrinsics().height(96), nan_pose.intrinsics().fx(48);
  nan_pose.intrinsics().fy(48), nan_pose.intrinsics().mount_height_m(0.5);
  nan_pose.depth_mm().assign(96 * 96, 1000);
  msg::DepthFrame wrong_size = nan_pose;
  wrong_size.pose().x(0.0);
  wrong_size.depth_mm().assign(100, 1000);
  msg::RobotPose bad_pose;
  bad_pose.robot_id("robot_0");
  bad_pose.pose().theta(std::numeric_limits<double>::infinity());
  msg::ActionCommand unknown_robot;
  unknown_robot.robot_id("nobody");
  unknown_robot.action(msg::ACTION_MOVE_FORWARD);
  msg::ActionCommand bad_action;
  bad_action.robot_id("robot_0");
  bad_action.action(static_cast<msg::Action>(42));
  auto write_bad_samples = [&] {
    for (int i = 0; i < 3; ++i) {
      depth.write(nan_pose);
      depth.write(wrong_size);
      poses.write(bad_pose);
      actions.write(unknown_robot);
      actions.write(bad_action);
    }
  };
  std::map<std::string, msg::ServiceHealth> seen;
  auto all_counted = [&] {
    for (auto& [k, v] : health_of(health)) seen[k] = v;
    return seen.count("mapping") && seen["mapping"].rejected() >= 6 && seen.count("planner") &&
           seen["planner"].rejected() >= 3 && seen.count("sim") && seen["sim"].rejected() >= 6;
  };
  // Written again while some service has not counted them yet: on a loaded
  // machine the planner took none of a first batch in 2 of 6 runs
  // (2026-12-24; cause not found: its reader had matched the writer, and the
  // recorder's, in the same process as the writer, took them).
  write_bad_samples();
  for (int again = 0; again < 10 && !run.wait(all_counted, 2s) && !run.recorder().done(); ++again) write_bad_samples();
  ASSERT_TRUE(run.wait([&] { return run.recorder().done(); }, 120s));
  EXPECT_EQ(run.recorder().status()->reason(), "horizon");
  ASSERT_TRUE(run.wait(all_counted, 20s)) << "mapping " << seen["mapping"].rejected() << ", planner "
                                          << seen["planner"].rejected() << ", sim " << seen["sim"].rejected();
  for (const char* name : {"mapping", "planner", "sim"}) EXPECT_TRUE(run.child(name).running()) << name;
  EXPECT_NE(run.log("mapping").find("pose.x is nan"), std::string::npos);
  EXPECT_NE(run.log("mapping").find("depth values for a 96 x 96 image"), std::string::npos);
  EXPECT_NE(run.log("sim").find("unknown action 42"), std::string::npos);
  EXPECT_NE(run.log("sim").find("'nobody'"), std::string::npos);
}

/// A participant that is not one of the services, writing to every topic a
/// service reads, with the QoS the services read them with.
class Stranger {
 public:
  explicit Stranger(std::uint32_t domain)
      : p_(domain, "stranger"),
        depth(p_, t::kDepth, t::sensors(false)),
        pose(p_, t::kPose, t::poses(false)),
        clock(p_, t::kClock, t::steps()),
        episode(p_, t::kEpisode, t::state_stream()),
        actions(p_, t::kActions, t::in(t::steps(), t::robot_partition("robot_0"))),
        status(p_, t::kPlannerStatus, t::steps()),
        patches(p_, t::kMapUpdates, t::map_updates(1)),
        snapshots(p_, t::kMapSnapshot, t::map_snapshot(1)),
        resync(p_, t::kMapResync, t::stream()),
        spawn(p_, t::kSpawn, t::stream()),
        remove(p_, t::kRemove, t::stream()),
        robots(p_, t::kRobots, t::presence()) {}

  /// Until the services' readers matched (the recorder's count too where it reads).
  bool matched(std::chrono::seconds timeout) {
    return depth.wait_for_readers(1, timeout) && pose.wait_for_readers(2, timeout) &&
           clock.wait_for_readers(3, timeout) && episode.wait_for_readers(3, timeout) &&
           actions.wait_for_readers(1, timeout) && status.wait_for_readers(2, timeout) &&
           resync.wait_for_readers(1, timeout) && spawn.wait_for_readers(1, timeout) &&
           remove.wait_for_readers(1, timeout) && robots.wait_for_readers(1, timeout);
  }

  dds::Participant p_;
  dds::Writer<msg::DepthFramePubSubType> depth;
  dds::Writer<msg::RobotPosePubSubType> pose;
  dds::Writer<msg::SimTickPubSubType> clock;
  dds::Writer<msg::EpisodeStatusPubSubType> episode;
  dds::Writer<msg::ActionCommandPubSubType> actions;
  dds::Writer<msg::PlannerStatusPubSubType> status;
  dds::Writer<msg::MapPatchPubSubType> patches;
  dds::Writer<msg::MapSnapshotPubSubType> snapshots;
  dds::Writer<msg::MapResyncRequestPubSubType> resync;
  dds::Writer<msg::SpawnRequestPubSubType> spawn;
  dds::Writer<msg::RemoveRequestPubSubType> remove;
  dds::Writer<msg::RobotInfoPubSubType> robots;
};

msg::DepthFrame good_frame(const std::string& robot, std::uint32_t episode, std::uint32_t step) {
  msg::DepthFrame f;
  f.robot_id(robot);
  f.episode(episode);
  f.step(step);
  f.intrinsics().width(96), f.intrinsics().height(96), f.intrinsics().fx(48), f.intrinsics().fy(48);
  f.intrinsics().cx(48), f.intrinsics().cy(48), f.intrinsics().max_range_m(3.2), f.intrinsics().mount_height_m(0.5);
  f.depth_mm().assign(96 * 96, 1000);
  return f;
}

/// One of each kind of bad sample on every topic a service reads: malformed
/// (over-long, empty, NaN, infinite, unknown enum, wrong size), and well
/// formed but about steps and episodes past and to come and robots unknown,
/// from a participant that is not the simulator or the planner.
void send_bad_samples(Stranger& s, int step) {
  const auto now = static_cast<std::uint32_t>(step);
  const double nan = std::nan("");
  const std::string huge(300, 'x');
  for (std::uint32_t episode : {0u, 1u, 1000000u})
    for (std::uint32_t at : {0u, now, now + 1, now + 25, 4000000000u}) {
      s.depth.write(good_frame("robot_0", episode, at));  // well formed, but not the simulator's
      s.depth.write(good_frame("nobody", episode, at));
      msg::RobotPose p;
      p.robot_id("robot_1"), p.episode(episode), p.step(at), p.pose().x(1.0);
      s.pose.write(p);
      msg::SimTick tick;
      tick.episode(episode), tick.step(at), tick.robots_alive({"robot_0", "ghost"});
      s.clock.write(tick);
      msg::ActionCommand a;
      a.robot_id("robot_0"), a.episode(episode), a.step(at), a.action(msg::ACTION_TURN_LEFT);
      s.actions.write(a);
      a.robot_id("nobody");
      s.actions.write(a);
      msg::PlannerStatus st;
      st.episode(episode), st.step(at), st.done(true), st.reason("no_reachable_frontier");
      s.status.write(st);
    }
  auto nan_frame = good_frame("robot_0", 0, now + 1);
  nan_frame.pose().x(nan);
  s.depth.write(nan_frame);
  auto short_frame = good_frame("robot_0", 0, now + 1);
  short_frame.depth_mm().resize(100);
  s.depth.write(short_frame);
  auto bad_intrinsics = good_frame("robot_2", 0, now + 1);
  bad_intrinsics.intrinsics().fx(-1);
  s.depth.write(bad_intrinsics);
  s.depth.write(good_frame("", 0, now + 1));
  s.depth.write(good_frame(std::string(200, 'r'), 0, now + 1));
  msg::RobotPose inf_pose;
  inf_pose.robot_id("robot_0"), inf_pose.step(now + 1), inf_pose.pose().theta(std::numeric_limits<double>::infinity());
  s.pose.write(inf_pose);
  msg::SimTick bad_tick;
  bad_tick.step(now + 1), bad_tick.robots_alive({"robot_0", "bad id"});
  s.clock.write(bad_tick);
  msg::EpisodeStatus future;
  future.episode(7), future.scene("elsewhere"), future.max_steps(10), future.step(5);
  future.map_frame().width(100), future.map_frame().height(100), future.map_frame().resolution(0.1);
  s.episode.write(future);
  future.episode(0), future.coverage_pct(nan);
  s.episode.write(future);
  future.coverage_pct(0), future.map_frame().resolution(0);
  s.episode.write(future);
  msg::ActionCommand bad_action;
  bad_action.robot_id("robot_0"), bad_action.step(now + 1), bad_action.action(static_cast<msg::Action>(42));
  s.actions.write(bad_action);
  msg::PlannerStatus long_reason;
  long_reason.step(now), long_reason.reason(std::string(5000, 'r'));
  s.status.write(long_reason);
  msg::MapPatch patch;
  patch.step(now + 1), patch.version(1000000), patch.tile_size(32), patch.encoding("rle2");
  s.patches.write(patch);
  msg::MapSnapshot snapshot;
  snapshot.step(now + 1), snapshot.version(1000000), snapshot.encoding("nonsense");
  s.snapshots.write(snapshot);
  msg::MapResyncRequest resync;
  resync.requester(std::string(100000, 'q'));
  s.resync.write(resync);
  msg::SpawnRequest spawn;
  spawn.request_id("fuzz-1"), spawn.robot_id(huge);  // killed the simulator once
  s.spawn.write(spawn);
  spawn.request_id("fuzz-2"), spawn.robot_id("bad id");
  s.spawn.write(spawn);
  spawn.request_id("fuzz-3"), spawn.robot_id("robot_0");  // taken
  s.spawn.write(spawn);
  spawn.request_id("fuzz-4"), spawn.robot_id(""), spawn.near_robot_id("nobody");
  s.spawn.write(spawn);
  spawn.request_id("fuzz-5"), spawn.near_robot_id(""), spawn.has_pose(true), spawn.pose().x(nan);
  s.spawn.write(spawn);
  spawn.request_id(std::string(1000, 'q')), spawn.has_pose(false);
  s.spawn.write(spawn);
  msg::RemoveRequest remove;
  remove.request_id("fuzz-6"), remove.robot_id("nobody");
  s.remove.write(remove);
  remove.request_id("fuzz-7"), remove.robot_id(huge);
  s.remove.write(remove);
  msg::RobotInfo claim;  // robot_0 is the simulator's: a second writer's claim is refused
  claim.robot_id("robot_0"), claim.source("stranger");
  s.robots.write(claim);
  claim.robot_id("bad id");
  s.robots.write(claim);
  claim.robot_id("r9"), claim.body().radius_m(nan);
  s.robots.write(claim);
}

/// The latest health sample of each service, with its rejections by reason.
struct SeenHealth {
  std::map<std::string, msg::ServiceHealth> by_service;
  void take(dds::Reader<msg::ServiceHealthPubSubType>& r) {
    while (auto s = r.take()) by_service[s->service()] = *s;
  }
  std::uint64_t count(const std::string& service, const std::string& reason) const {
    auto it = by_service.find(service);
    if (it == by_service.end()) return 0;
    for (const auto& c : it->second.rejections())
      if (c.reason() == reason) return c.count();
    return 0;
  }
  std::string describe() const {
    std::string out;
    for (const auto& [name, h] : by_service) {
      out += name + ":";
      for (const auto& c : h.rejections()) out += " " + c.reason() + "=" + std::to_string(c.count());
      out += "\n";
    }
    return out;
  }
};

// Hardening: a participant that is none of the services sends bad samples of
// every kind to every topic a service reads while a lockstep run goes on.
// The services keep serving, the run is the in-process episode bit for bit,
// and every rejection is counted by reason on services/health.
TEST(Services, AStrangersBadSamplesOnEveryTopicChangeNothingAndAreCountedByReason) {
  const std::uint64_t seed = 12;
  const Config config = config_with_seed(seed);
  ServiceRun run("stranger", config);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  dds::Reader<msg::ServiceHealthPubSubType> health(run.participant(), t::kHealth, t::presence());
  Stranger stranger(run.domain());
  run.start_all("gibson-middle:1", seed, "coscan");
  ASSERT_TRUE(stranger.matched(30s));
  // The services (and this test's recorder) follow the simulator and the
  // planner they heard first: let them. The stranger's samples arrive in
  // process at once, the services' over UDP: under load a recorder that had
  // not yet heard the planner's status followed the stranger.
  ASSERT_TRUE(run.wait([&] { return run.step() >= 3 && run.recorder().heard_planner(); }, 60s));
  for (int round = 0; round < 5 && !run.recorder().done(); ++round) {
    send_bad_samples(stranger, std::max(run.step(), 0));
    run.recorder().poll();
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_FALSE(run.recorder().done()) << "the run ended before the stranger was done: use a larger scene";
  const episode::EpisodeResult dds = final_result(run, "coscan", seed);
  expect_same_run(dds, in_process(config, "gibson-middle:1", "coscan"));
  for (const char* name : {"mapping", "planner", "sim"}) EXPECT_TRUE(run.child(name).running()) << name;

  SeenHealth seen;
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"mapping", dds::reason::kForeign},  {"mapping", dds::reason::kNotFinite}, {"mapping", dds::reason::kBadSize},
      {"mapping", dds::reason::kBadId},    {"mapping", dds::reason::kTooLong},   {"mapping", dds::reason::kOutOfRange},
      {"planner", dds::reason::kForeign},  {"planner", dds::reason::kNotFinite}, {"planner", dds::reason::kBadId},
      {"sim", dds::reason::kForeign},      {"sim", dds::reason::kBadEnum},       {"sim", dds::reason::kTooLong},
      {"sim", dds::reason::kBadId},        {"sim", dds::reason::kRefused},       {"sim", dds::reason::kNotFinite}};
  EXPECT_TRUE(run.wait(
      [&] {
        seen.take(health);
        return std::all_of(expected.begin(), expected.end(),
                           [&](const auto& e) { return seen.count(e.first, e.second) > 0; });
      },
      20s))
      << seen.describe();
  EXPECT_NE(run.log("sim").find("not from the planner this service follows"), std::string::npos);
  EXPECT_NE(run.log("mapping").find("not from the simulator this service follows"), std::string::npos);
}

/// Random samples: every field drawn from values that break it and values
/// that do not, on every topic, seeded and bounded in count.
class Fuzzer {
 public:
  explicit Fuzzer(std::uint64_t seed) : rng_(seed) {}

  std::string text() {
    switch (pick(6)) {
      case 0: return "";
      case 1: return std::string(pick(400), static_cast<char>('a' + pick(26)));
      case 2: return "robot_" + std::to_string(pick(4));
      case 3: return std::string(1, static_cast<char>(pick(256)));
      case 4: return "bad id";
      default: return std::string(pick(70), 'r');
    }
  }
  double number() {
    static const double odd[] = {std::nan(""), std::numeric_limits<double>::infinity(),
                                 -std::numeric_limits<double>::infinity(), 1e300, -1e300, 0.0, -1.0};
    return pick(2) ? odd[pick(7)] : std::uniform_real_distribution<double>(-50, 50)(rng_);
  }
  std::uint32_t count() {
    static const std::uint32_t odd[] = {0u, 1u, 2u, 100u, 65535u, 4294967295u};
    return odd[pick(6)];
  }
  std::size_t pick(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }

  void send_one(Stranger& s) {
    switch (pick(12)) {
      case 0: {
        auto f = good_frame(text(), count(), count());
        f.pose().x(number()), f.pose().theta(number()), f.intrinsics().fx(number());
        f.intrinsics().width(static_cast<std::uint16_t>(count())), f.depth_mm().resize(pick(2) ? 96 * 96 : pick(20000));
        s.depth.write(f);
        break;
      }
      case 1: {
        msg::RobotPose p;
        p.robot_id(text()), p.episode(count()), p.step(count()), p.pose().x(number()), p.pose().theta(number());
        s.pose.write(p);
        break;
      }
      case 2: {
        msg::SimTick t;
        t.episode(count()), t.step(count()), t.last(pick(2));
        for (std::size_t i = pick(5); i > 0; --i) t.robots_alive().push_back(text());
        s.clock.write(t);
        break;
      }
      case 3: {
        msg::EpisodeStatus e;
        e.episode(count()), e.step(count()), e.max_steps(count()), e.scene(text()), e.coverage_pct(number());
        e.map_frame().width(static_cast<std::uint16_t>(count())), e.map_frame().height(static_cast<std::uint16_t>(count()));
        e.map_frame().resolution(number()), e.done(pick(2));
        s.episode.write(e);
        break;
      }
      case 4: {
        msg::ActionCommand a;
        a.robot_id(text()), a.episode(count()), a.step(count()), a.action(static_cast<msg::Action>(pick(6)));
        s.actions.write(a);
        break;
      }
      case 5: {
        msg::PlannerStatus st;
        st.episode(count()), st.step(count()), st.done(pick(2)), st.reason(text()), st.plan_ms_total(number());
        s.status.write(st);
        break;
      }
      case 6: {
        msg::MapPatch p;
        p.episode(count()), p.step(count()), p.version(count()), p.tile_size(static_cast<std::uint16_t>(count()));
        p.encoding(pick(2) ? "rle2" : text());
        msg::MapTile tile;
        tile.tile_x(static_cast<std::uint16_t>(count())), tile.data().assign(pick(3000), static_cast<std::uint8_t>(pick(256)));
        p.tiles().push_back(tile);
        s.patches.write(p);
        break;
      }
      case 7: {
        msg::MapSnapshot m;
        m.episode(count()), m.version(count()), m.encoding(pick(2) ? "rle2" : text());
        m.frame().width(static_cast<std::uint16_t>(count())), m.frame().resolution(number());
        m.data().assign(pick(3000), static_cast<std::uint8_t>(pick(256)));
        s.snapshots.write(m);
        break;
      }
      case 8: {
        msg::MapResyncRequest r;
        r.requester(text()), r.have_version(count());
        s.resync.write(r);
        break;
      }
      case 9: {  // always broken somewhere: a well-formed spawn is a robot that joins, by design
        msg::SpawnRequest r;
        r.request_id(text()), r.robot_id(pick(2) ? "bad id" : std::string(65 + pick(300), 'x'));
        r.near_robot_id(text()), r.has_pose(pick(2)), r.pose().x(number());
        s.spawn.write(r);
        break;
      }
      case 10: {
        msg::RemoveRequest r;
        r.request_id(text()), r.robot_id(pick(2) ? "nobody" : text());
        if (r.robot_id().rfind("robot_", 0) == 0) r.robot_id("nobody");  // removing a robot is a request, not an attack
        s.remove.write(r);
        break;
      }
      default: {  // a well-formed announcement is a robot that joins, by design: broken ids only
        msg::RobotInfo info;
        info.robot_id(pick(2) ? "bad id" : std::string(65 + pick(150), 'x'));
        info.source(text()), info.body().radius_m(number()), info.state(static_cast<msg::RobotState>(pick(4)));
        s.robots.write(info);
      }
    }
  }

 private:
  std::mt19937_64 rng_;
};

// A seeded random fuzzer over the same message types: 3000 samples while a
// lockstep run goes on. The run still equals the in-process episode.
TEST(Services, ARandomFuzzerOverEveryTopicChangesNothing) {
  const std::uint64_t seed = 13;
  const Config config = config_with_seed(seed);
  ServiceRun run("fuzz", config);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  dds::Reader<msg::ServiceHealthPubSubType> health(run.participant(), t::kHealth, t::presence());
  Stranger stranger(run.domain());
  run.start_all("gibson-middle:1", seed, "coscan");
  ASSERT_TRUE(stranger.matched(30s));
  // The recorder follows the first planner it hears: the fuzzer's forged
  // statuses must not come first (seen once: a late match of plan/status).
  ASSERT_TRUE(run.wait([&] { return run.step() >= 3 && run.recorder().heard_planner(); }, 60s));
  Fuzzer fuzzer(seed);
  const auto until = Clock::now() + 20s;
  int sent = 0;
  for (; sent < 3000 && Clock::now() < until && !run.recorder().done(); ++sent) {
    fuzzer.send_one(stranger);
    if (sent % 50 == 0) run.recorder().poll(), std::this_thread::sleep_for(2ms);
  }
  EXPECT_GE(sent, 300) << "the run ended before the fuzzer sent enough: use a larger scene";
  const episode::EpisodeResult dds = final_result(run, "coscan", seed);
  expect_same_run(dds, in_process(config, "gibson-middle:1", "coscan"));
  for (const char* name : {"mapping", "planner", "sim"}) EXPECT_TRUE(run.child(name).running()) << name;
  SeenHealth seen;
  EXPECT_TRUE(run.wait(
      [&] {
        seen.take(health);
        std::uint64_t total = 0;
        for (const auto& [name, h] : seen.by_service) total += h.rejected();
        return total > 0;
      },
      20s));
  std::printf("fuzzer: %d samples; rejected by reason:\n%s", sent, seen.describe().c_str());
}


// ---- DDS Security: deploy/security/make-fleet-security's CA, identities,
// signed governance and permissions, and a secure profile per identity.

/// A fleet's security files, made in a folder of the test's own and removed
/// with it.
class FleetKeys {
 public:
  /// `base`: the profile the secure ones extend (empty: loopback.xml).
  explicit FleetKeys(const std::string& name, const std::vector<std::string>& robots = {},
                     const std::string& base = "")
      : dir_(fs::temp_directory_path() / ("comap-keys-" + name + "-" + std::to_string(getpid()))) {
    fs::remove_all(dir_);
    std::string command = std::string(COMAP_SOURCE_DIR) + "/deploy/security/make-fleet-security " + dir_.string();
    if (!base.empty()) command += " --profile " + base;
    for (const auto& r : robots) command += " --robot " + r;
    const std::string log = dir_.string() + ".log";
    const int code = std::system((command + " > " + log + " 2>&1").c_str());
    made_ = code == 0;
    if (!made_) why_ = testing::read_text(log);
    fs::remove(log);
  }
  ~FleetKeys() { fs::remove_all(dir_); }
  bool made() const { return made_; }
  const std::string& why_not() const { return why_; }
  std::string profile(const std::string& identity) const { return (dir_ / identity / "profile.xml").string(); }
  fs::path dir() const { return dir_; }

 private:
  fs::path dir_;
  bool made_ = false;
  std::string why_;
};

/// The three services of a run, each with its own identity.
void use_service_identities(ServiceRun& run, const FleetKeys& keys) {
  for (const char* service : {"sim", "mapping", "planner"}) run.use_profile(service, keys.profile(service));
}

// Every service authenticated, its reads and writes access controlled, its
// data encrypted: the lockstep run still repeats the in-process episode.
TEST(Security, ALockstepRunWithEveryServiceAuthenticatedRepeatsTheInProcessEpisode) {
  const FleetKeys keys("lockstep");
  ASSERT_TRUE(keys.made()) << keys.why_not();
  ::setenv("COMAP_DDS_PROFILE", keys.profile("operator").c_str(), 1);  // this test's recorder
  const std::uint64_t seed = 11;
  const Config config = config_with_seed(seed);
  {
    ServiceRun run("secure-lockstep", config);
    SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
    use_service_identities(run, keys);
    run.start_all("gibson-small:1", seed, "coscan");
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));
  }
  ::unsetenv("COMAP_DDS_PROFILE");
}

// The run across two hosts (above), every participant with its identity on
// secure profiles made from lan.xml: still the in-process episode, and the
// frames crossed the link.
TEST(Security, ALockstepRunAcrossTwoHostsWithEveryServiceAuthenticatedRepeatsTheInProcessEpisode) {
  std::string why_not;
  const auto hosts = testing::TwoHosts::create(why_not);
  if (!hosts) GTEST_SKIP() << "cannot make two hosts here: " << why_not;
  ASSERT_TRUE(hosts->enter(0)) << "cannot enter " << hosts->name(0);
  const FleetKeys keys("across-hosts", {}, COMAP_LAN_PROFILE);
  ASSERT_TRUE(keys.made()) << keys.why_not();
  ::setenv("COMAP_DDS_PROFILE", keys.profile("operator").c_str(), 1);
  const std::uint64_t seed = 11;
  const Config config = config_with_seed(seed);
  {
    ServiceRun run("secure-across-hosts", config);
    use_service_identities(run, keys);
    start_across_hosts(run, *hosts, seed);
    const episode::EpisodeResult dds = final_result(run, "coscan", seed);
    expect_same_run(dds, in_process(config, "gibson-small:1", "coscan"));
    EXPECT_GT(hosts->bytes_sent(0), 5'000'000U) << "the simulator's frames did not cross the link";
  }
  ::unsetenv("COMAP_DDS_PROFILE");
}

// A running secure fleet, the operator's identity as the control: it reads
// the map and the simulator answers its spawn request. A participant with no
// identity, and one whose identity a CA of another fleet signed, do the same
// and get nothing: no map, no reply, no robot. A robot's identity may not
// write poses or spawn requests, nor read the map: refused where it asks.
// It reads its own goals and actions (plan/goals and control/actions in its
// partition, robot/r1) and no other robot's: a reader in another robot's
// partition, in every robot's or in the default one is refused, while the
// operator reads every robot's. Robot r1's own process (comap-robot) runs
// on that identity: it joins the fleet and follows its goals.
TEST(Security, WithoutAnIdentityOfTheFleetNoMapIsReadNoRobotSpawnedAndARobotKeepsToItsGrants) {
  const FleetKeys keys("fleet", {"r1"});
  ASSERT_TRUE(keys.made()) << keys.why_not();
  const FleetKeys other("other-fleet");
  ASSERT_TRUE(other.made()) << other.why_not();
  ::setenv("COMAP_DDS_PROFILE", keys.profile("operator").c_str(), 1);
  {
    const std::uint64_t seed = 4;
    ServiceRun run("secure-fleet", config_with_seed(seed), true);
    SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
    use_service_identities(run, keys);
    run.start_all("gibson-large:1", seed, "greedy", {"--max-steps", "5000"});
    ASSERT_TRUE(run.wait([&] { return run.step() >= 10; }, 60s)) << run.log("sim");
    run.use_profile("r1", keys.profile("robot-r1"));  // a robot's own process, with its identity
    run.start("r1", "comap-robot", {"--id", "r1"});

    // Strangers: the same requests and reads as the operator's below.
    auto watch = [&](dds::Participant& p, const std::string& robot) {
      auto snapshots = std::make_unique<dds::Reader<msg::MapSnapshotPubSubType>>(p, t::kMapSnapshot, t::map_snapshot());
      auto replies = std::make_unique<dds::Reader<msg::FleetReplyPubSubType>>(p, t::kFleetReply, t::stream());
      auto spawn = std::make_unique<dds::Writer<msg::SpawnRequestPubSubType>>(p, t::kSpawn, t::stream());
      msg::SpawnRequest add;
      add.robot_id(robot);
      add.near_robot_id("robot_0");
      add.request_id("spawn-" + robot);
      return std::make_tuple(std::move(snapshots), std::move(replies), std::move(spawn), add);
    };
    dds::Participant no_identity(run.domain(), "no-identity", std::string(COMAP_SOURCE_DIR) + "/deploy/profiles/loopback.xml");
    dds::Participant foreign(run.domain(), "foreign-identity", other.profile("operator"));
    auto stranger = watch(no_identity, "intruder");
    auto foreigner = watch(foreign, "foreigner");
    const auto deadline = Clock::now() + 5s;
    while (Clock::now() < deadline) {  // requests sent again and again: none may get through
      std::get<2>(stranger)->write(std::get<3>(stranger));
      std::get<2>(foreigner)->write(std::get<3>(foreigner));
      std::this_thread::sleep_for(250ms);
    }

    // The operator: its spawn answered, the map read.
    msg::SpawnRequest add;
    add.robot_id("scout");
    add.near_robot_id("robot_0");
    const auto joined = fleet_request<msg::SpawnRequestPubSubType>(run.participant(), t::kSpawn, add, "add-scout");
    EXPECT_TRUE(joined.ok()) << joined.error();
    dds::Reader<msg::MapSnapshotPubSubType> map(run.participant(), t::kMapSnapshot, t::map_snapshot());
    EXPECT_TRUE(map.take(10s).has_value()) << "the operator read no map snapshot";

    for (auto* who : {&stranger, &foreigner}) {
      auto& [snapshots, replies, spawn, request] = *who;
      SCOPED_TRACE(request.robot_id());
      EXPECT_EQ(spawn->matched_readers(), 0);
      EXPECT_EQ(snapshots->matched_writers(), 0);
      EXPECT_FALSE(snapshots->take().has_value()) << "a map snapshot reached a participant without the fleet's identity";
      EXPECT_FALSE(replies->take().has_value()) << "the simulator answered a participant without the fleet's identity";
    }
    // Nor did the simulator see their requests: it knows no such robots.
    dds::Reader<msg::RobotInfoPubSubType> robots(run.participant(), t::kRobots, t::presence());
    std::set<std::string> seen;
    const auto until = Clock::now() + 2s;
    while (Clock::now() < until)
      if (auto r = robots.take(100ms)) seen.insert(r->robot_id());
    EXPECT_TRUE(seen.count("scout")) << "the operator's robot is not in the fleet";
    EXPECT_TRUE(seen.count("r1")) << "robot r1's own process is not in the fleet:\n" << run.log("r1");
    EXPECT_FALSE(seen.count("intruder"));
    EXPECT_FALSE(seen.count("foreigner"));

    // A robot's identity: refused what its permissions do not grant, by name.
    dds::Participant robot(run.domain(), "comap-robot-r1", keys.profile("robot-r1"));
    auto refused = [&](const std::function<void()>& make, const std::string& topic) {
      try {
        make();
        ADD_FAILURE() << "robot-r1 was let onto " << topic;
      } catch (const Exception& e) {
        EXPECT_NE(std::string(e.what()).find("'" + topic + "'"), std::string::npos) << e.what();
      }
    };
    refused([&] { dds::Writer<msg::RobotPosePubSubType> w(robot, t::kPose, t::poses(true)); }, t::kPose);
    refused([&] { dds::Writer<msg::DepthFramePubSubType> w(robot, t::kDepth, t::sensors(true)); }, t::kDepth);
    refused([&] { dds::Writer<msg::SpawnRequestPubSubType> w(robot, t::kSpawn, t::stream()); }, t::kSpawn);
    refused([&] { dds::Reader<msg::MapSnapshotPubSubType> r(robot, t::kMapSnapshot, t::map_snapshot()); }, t::kMapSnapshot);
    for (const std::string& other_partition : {t::robot_partition("robot_0"), std::string(t::kEveryRobot), std::string()}) {
      SCOPED_TRACE("partition '" + other_partition + "'");
      refused([&] { dds::Reader<msg::ActionCommandPubSubType> r(robot, t::kActions, t::in(t::steps(), other_partition)); },
              t::kActions);
      refused([&] { dds::Reader<msg::GoalAssignmentPubSubType> r(robot, t::kGoals, t::in(t::state_stream(), other_partition)); },
              t::kGoals);
    }
    // Its own, and only its own; the operator's reader of every robot's, beside
    // it, hears the others'.
    dds::Reader<msg::ActionCommandPubSubType> actions(robot, t::kActions, t::in(t::steps(), t::robot_partition("r1")));
    dds::Reader<msg::GoalAssignmentPubSubType> goals(robot, t::kGoals, t::in(t::state_stream(), t::robot_partition("r1")));
    dds::Reader<msg::ActionCommandPubSubType> every(run.participant(), t::kActions, t::in(t::steps(), t::kEveryRobot));
    std::set<std::string> r1_told, operator_told;
    int r1_goals = 0;
    for (const auto until = Clock::now() + 5s; Clock::now() < until;) {
      if (auto a = actions.take(50ms)) r1_told.insert(a->robot_id());
      if (auto g = goals.take()) r1_told.insert(g->robot_id()), ++r1_goals;
      while (auto a = every.take()) operator_told.insert(a->robot_id());
    }
    EXPECT_EQ(r1_told, std::set<std::string>{"r1"}) << "robot-r1 read other robots' goals or actions, or none";
    EXPECT_GT(r1_goals, 0) << "robot-r1 read no goal of its own";
    EXPECT_TRUE(operator_told.count("robot_0") && operator_told.count("r1")) << operator_told.size();
    EXPECT_NE(run.log("r1").find("goal ("), std::string::npos) << "comap-robot r1 logged no goal:\n" << run.log("r1");
  }
  ::unsetenv("COMAP_DDS_PROFILE");
}

// An identity whose permissions are rewritten and signed by anyone but the
// fleet's CA cannot join at all.
TEST(Security, PermissionsNotSignedByTheFleetsCaAreRefusedWhereTheyAreLoaded) {
  const FleetKeys keys("forged", {"r1"});
  ASSERT_TRUE(keys.made()) << keys.why_not();
  auto lease = lease_domain();
  {  // as made, the identity joins
    dds::Participant p(lease.domain(), "robot-r1", keys.profile("robot-r1"));
  }
  const fs::path robot = keys.dir() / "robot-r1";
  std::string xml = testing::read_text(robot / "permissions.xml");
  const std::string grant = "<topic>fleet/robots</topic>";
  ASSERT_NE(xml.find(grant), std::string::npos);
  xml.replace(xml.find(grant), grant.size(), grant + "<topic>state/pose</topic>");
  std::ofstream(robot / "permissions.xml") << xml;
  const std::string sign = "openssl smime -sign -text -in " + (robot / "permissions.xml").string() + " -out " +
                           (robot / "permissions.p7s").string() + " -signer " + (robot / "cert.pem").string() +
                           " -inkey " + (robot / "key.pem").string() + " 2>/dev/null";
  ASSERT_EQ(std::system(sign.c_str()), 0);
  try {
    dds::Participant p(lease.domain(), "forger", keys.profile("robot-r1"));
    ADD_FAILURE() << "a participant with forged permissions joined domain " << lease.domain();
  } catch (const Exception& e) {
    EXPECT_NE(std::string(e.what()).find("cannot join DDS domain"), std::string::npos) << e.what();
  }
}


// A client on Eclipse Cyclone DDS (interop/cyclone: idlc's types from the
// same IDL, no Fast DDS linked) beside the Fast DDS services of a real-time
// run: it sees the three services and the robots, reads the map, follows the
// episode to its end with the coverage this test's Fast DDS recorder reads,
// and asks for a robot, which the simulator adds. A second client whose map
// reader keeps the default shared ownership follows the same episode and
// gets no map: the map's writers are exclusive.
TEST(Interop, ACycloneDdsClientReadsTheFleetAndTheMapAndAddsARobot) {
  const std::string client = std::string(COMAP_BIN_DIR) + "/comap-cyclone";
  if (!fs::exists(client)) GTEST_SKIP() << "no " << client << ": built where Cyclone DDS is (./dev installs cyclonedds-dev)";
  const std::uint64_t seed = 4;
  ServiceRun run("cyclone", config_with_seed(seed), true);
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  run.start_all("gibson-large:1", seed, "greedy", {"--max-steps", "300"});
  const std::string domain = std::to_string(run.domain());
  cli::ChildProcess cyclone("comap-cyclone", client,
                            {"--domain", domain, "--spawn", "cyclone-scout", "--near", "robot_0", "--until-done",
                             "--wait", "120"},
                            run.path("cyclone.log"));
  cli::ChildProcess shared("comap-cyclone shared", client,
                           {"--domain", domain, "--map-ownership", "shared", "--until-done", "--wait", "120"},
                           run.path("cyclone-shared.log"));
  const episode::EpisodeResult r = final_result(run, "greedy", seed);
  for (const auto until = Clock::now() + 30s; (cyclone.running() || shared.running()) && Clock::now() < until;)
    std::this_thread::sleep_for(50ms);
  const std::string said = run.log("cyclone"), said_shared = run.log("cyclone-shared");
  ASSERT_FALSE(cyclone.running()) << said;
  ASSERT_FALSE(shared.running()) << said_shared;
  EXPECT_EQ(cyclone.exit_code(), 0) << said;
  EXPECT_NE(said.find("robot 'cyclone-scout' added"), std::string::npos) << said;
  for (const char* line : {"service sim (sim)", "service mapping (mapping)", "service planner (planner)",
                           "robot robot_0 (sim)", "robot robot_2 (sim)", "robot cyclone-scout (sim)",
                           "map snapshot: version ", "480 x 480 cells of 0.100 m"})
    EXPECT_NE(said.find(line), std::string::npos) << "'" << line << "' not in:\n" << said;
  char last[160];
  std::snprintf(last, sizeof last, "step %d of 300, coverage %.3f %%, done: horizon", r.steps, r.coverage_pct);
  EXPECT_NE(said.find(last), std::string::npos) << "expected '" << last << "' in:\n" << said;
  EXPECT_TRUE(std::any_of(r.robot_records.begin(), r.robot_records.end(),
                          [](const auto& rec) { return rec.id.str() == "cyclone-scout"; }))
      << "the recorder saw no robot 'cyclone-scout'";

  EXPECT_EQ(shared.exit_code(), 0) << said_shared;
  EXPECT_NE(said_shared.find(last), std::string::npos) << said_shared;
  EXPECT_EQ(said_shared.find("map snapshot: version"), std::string::npos) << said_shared;
  EXPECT_NE(said_shared.find("no map snapshot"), std::string::npos) << said_shared;
}

}  // namespace
}  // namespace comap
