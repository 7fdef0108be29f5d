// `comap up` as a user runs it, on a leased DDS domain: kill -9 of each
// service in turn while a real-time run goes on, and a service that crashes
// in a loop. The services, comap up and comap status are the real programs
// from build/bin; this test watches the domain with a participant of its own.
//
// Prints the time from each kill to the first step after it (the restarted
// planner's first plan/status, the restarted mapping service's first map
// patch, the restarted simulator's first tick past step 0), the figures
// docs/topics.md reports; nothing is asserted on them.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/healthPubSubTypes.h"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "services.hpp"
#include "../file_contents.hpp"

namespace comap {
namespace {

namespace fs = std::filesystem;
namespace t = dds::topics;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

dds::DomainLease lease_domain() {
  auto lease = dds::DomainLease::acquire(1, 200);
  if (!lease) throw std::runtime_error("every DDS domain in 1..200 is held by another test");
  return std::move(*lease);
}

using testing::read_text;

/// `comap up` on a domain of its own, and what the test sees of the domain.
class UpRun {
 public:
  explicit UpRun(const std::string& name)
      : lease_(lease_domain()),
        domain_(lease_.domain()),
        dir_(fs::temp_directory_path() / ("comap-up-" + name + "-" + std::to_string(getpid()))),
        participant_(domain_, "supervision_test"),
        health_(participant_, t::kHealth, t::presence()),
        episodes_(participant_, t::kEpisode, t::state_stream()),
        ticks_(participant_, t::kClock, t::steps()),
        statuses_(participant_, t::kPlannerStatus, t::steps()),
        patches_(participant_, t::kMapUpdates, t::map_updates(0)) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~UpRun() {
    for (auto& p : others_) p.stop();
    if (up_) up_->stop(10000ms);
  }

  void start_up(std::vector<std::string> args) {
    args.insert(args.begin(), {"up", "--domain", std::to_string(domain_), "--out", (dir_ / "up").string()});
    up_.emplace("comap up", std::string(COMAP_BIN_DIR) + "/comap", args, (dir_ / "up.log").string());
  }
  void start_robot(const std::string& id) {
    others_.emplace_back("robot " + id, std::string(COMAP_BIN_DIR) + "/comap-robot",
                         std::vector<std::string>{"--domain", std::to_string(domain_), "--id", id},
                         (dir_ / (id + ".log")).string());
  }
  /// What `comap robot add` prints, or why it failed.
  std::string comap(const std::vector<std::string>& args, const std::string& log) {
    cli::ChildProcess p("comap", std::string(COMAP_BIN_DIR) + "/comap", args, (dir_ / log).string());
    const auto deadline = Clock::now() + 60s;
    while (p.running() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
    p.stop();
    return read_text(dir_ / log);
  }
  std::string up_log() const { return read_text(dir_ / "up.log"); }
  std::uint32_t domain() const { return domain_; }
  cli::ChildProcess& up() { return *up_; }

  /// Takes what came in: health by service, the episode, ticks, the first
  /// plan/status and map patch since `mark()`. Fails the test if the
  /// explored area of an episode ever goes backwards.
  void poll() {
    while (auto s = health_.take())
      if (s->state() != "stopped") health[s->service()] = *s;
    while (auto e = episodes_.take()) {
      auto& most = explored_[e->episode()];
      EXPECT_GE(e->explored_m2(), most) << "episode " << e->episode() << " step " << e->step()
                                        << ": the explored area went backwards";
      most = std::max(most, e->explored_m2());
      episode = *e;
    }
    while (auto k = ticks_.take()) {
      if (!tick || std::make_pair(k->episode(), k->step()) > std::make_pair(tick->episode(), tick->step())) tick = *k;
      if (!first_tick_since_mark && k->episode() > mark_episode_ && k->step() >= 1) first_tick_since_mark = Clock::now();
    }
    while (statuses_.take())
      if (!first_status_since_mark) first_status_since_mark = Clock::now();
    while (patches_.take())
      if (!first_patch_since_mark) first_patch_since_mark = Clock::now();
  }
  /// Forgets the firsts: the next ones are those after a kill.
  void mark() {
    poll();
    first_status_since_mark.reset(), first_patch_since_mark.reset(), first_tick_since_mark.reset();
    mark_episode_ = tick ? tick->episode() : 0;
  }
  /// Polls until `until` holds or `timeout` passes; fails if comap up exits.
  bool wait(const std::function<bool()>& until, std::chrono::seconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      poll();
      if (until()) return true;
      if (up_ && !up_->running()) {
        ADD_FAILURE() << "comap up exited with code " << up_->exit_code() << ":\n" << up_log();
        return false;
      }
      std::this_thread::sleep_for(2ms);
    }
    return false;
  }
  bool alive(const std::string& robot) const {
    return tick && std::count(tick->robots_alive().begin(), tick->robots_alive().end(), robot) > 0;
  }

  std::map<std::string, msg::ServiceHealth> health;
  std::optional<msg::EpisodeStatus> episode;
  std::optional<msg::SimTick> tick;
  std::optional<Clock::time_point> first_status_since_mark, first_patch_since_mark, first_tick_since_mark;

 private:
  dds::DomainLease lease_;
  std::uint32_t domain_;
  fs::path dir_;
  dds::Participant participant_;
  dds::Reader<msg::ServiceHealthPubSubType> health_;
  dds::Reader<msg::EpisodeStatusPubSubType> episodes_;
  dds::Reader<msg::SimTickPubSubType> ticks_;
  dds::Reader<msg::PlannerStatusPubSubType> statuses_;
  dds::Reader<msg::MapPatchPubSubType> patches_;
  std::map<std::uint32_t, double> explored_;
  std::uint32_t mark_episode_{0};
  std::optional<cli::ChildProcess> up_;
  std::vector<cli::ChildProcess> others_;
};

TEST(Supervision, EachServiceKilledUnderComapUpIsRestartedAndTheFleetCarriesOn) {
  UpRun run("kill");
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  // Defaults otherwise: real time, episode after episode, restarts on.
  run.start_up({"--scene", "gibson-large:1", "--robots", "2", "--rate-hz", "10", "--seed", "5"});
  run.start_robot("scout");
  ASSERT_TRUE(run.wait([&] { return run.tick && run.tick->step() >= 10 && run.alive("scout"); }, 120s))
      << run.up_log();
  const std::string add = run.comap({"robot", "add", "--domain", std::to_string(run.domain()), "--id", "added",
                                     "--timeout", "30"},
                                    "add.log");
  ASSERT_NE(add.find("robot 'added' added"), std::string::npos) << add;
  ASSERT_TRUE(run.wait([&] { return run.alive("added"); }, 60s));

  std::map<std::string, double> seconds_to_first_step;
  for (const std::string name : {"planner", "mapping", "sim"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(run.wait([&] { return run.health.count(name) && run.health[name].state() == "running"; }, 60s));
    const msg::ServiceHealth before = run.health[name];
    const std::uint32_t episode_before = run.tick->episode(), step_before = run.tick->step();
    const auto killed = Clock::now();
    ASSERT_EQ(kill(before.pid(), SIGKILL), 0) << name << " pid " << before.pid();
    // What the killed process sent just before is on its way for a moment
    // yet; no restarted process is up within 100 ms (a participant alone
    // takes longer), so what comes after this is the new one's.
    std::this_thread::sleep_for(100ms);
    run.mark();

    // Up again: a new process that counts the restart, and steps after the
    // kill (for the simulator: of the next episode, which it starts).
    auto& first = name == "planner" ? run.first_status_since_mark
                  : name == "mapping" ? run.first_patch_since_mark
                                      : run.first_tick_since_mark;
    ASSERT_TRUE(run.wait(
        [&] {
          const auto it = run.health.find(name);
          return it != run.health.end() && it->second.pid() != before.pid() &&
                 it->second.restarts() == before.restarts() + 1 && first.has_value();
        },
        120s))
        << run.up_log();
    seconds_to_first_step[name] = std::chrono::duration<double>(*first - killed).count();
    if (name == "sim") {
      EXPECT_GT(run.tick->episode(), episode_before);
      // The episode it names is a new one, and the ticks have reached it (the
      // fleet may be an episode further by now: here the restarted
      // simulator's first ticks once reached this test 72 s after the kill).
      std::smatch m;
      const std::string log = run.up_log();
      ASSERT_TRUE(std::regex_search(log, m, std::regex("the restarted simulator starts episode ([0-9]+)"))) << log;
      const auto restarted = static_cast<std::uint32_t>(std::stoul(m[1].str()));
      EXPECT_GT(restarted, episode_before) << log;
      EXPECT_LE(restarted, run.tick->episode()) << log;
    }
    const std::uint32_t episode_now = run.tick->episode(), step_now = run.tick->step();
    ASSERT_TRUE(run.wait(
        [&] {
          return run.tick->episode() > episode_now || run.tick->step() >= step_now + 10;
        },
        60s))
        << "the fleet did not carry on after the " << name << " came back (it was at step " << step_before << ")";
    // The robot with a process of its own announces itself to the new
    // simulator; the one the simulator spawned, comap up asks it for again.
    EXPECT_TRUE(run.wait([&] { return run.alive("scout") && run.alive("added"); }, 60s))
        << "robots alive at step " << run.tick->step() << " of episode " << run.tick->episode() << ":\n"
        << run.up_log();
    // The old simulator's announcement of it lives until its lease lapses, so
    // the robot may show alive before the new one answered: wait for that.
    if (name == "sim") {
      EXPECT_TRUE(run.wait(
          [&] {
            return run.up_log().find("robot 'added' is back: the restarted simulator spawned it again") !=
                   std::string::npos;
          },
          60s))
          << run.up_log();
    }

    const std::regex restart_line("comap up: " + name + " \\(pid " + std::to_string(before.pid()) +
                                  "\\) killed by signal 9 \\(SIGKILL\\) after [0-9.]+ s up; restart " +
                                  std::to_string(before.restarts() + 1) + " ");
    EXPECT_TRUE(std::regex_search(run.up_log(), restart_line)) << run.up_log();
    const std::string status = run.comap({"status", "--domain", std::to_string(run.domain()), "--wait", "3"},
                                         "status-" + name + ".log");
    const std::regex status_line("\n  " + name + " +pid [0-9]+ +[a-z]+ +up [0-9hms]+ +restarts " +
                                 std::to_string(before.restarts() + 1) + " ");
    EXPECT_TRUE(std::regex_search(status, status_line)) << status;
  }
  for (const auto& [name, s] : seconds_to_first_step)
    std::printf("kill -9 of the %s -> first step after it: %.2f s\n", name.c_str(), s);
  EXPECT_TRUE(run.up().running());
}

TEST(Supervision, ComapUpWithoutModeOptionsKeepsTheFleetUpEpisodeAfterEpisodeWithTheRobotsThatJoined) {
  UpRun run("stays-up");
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  // No --mode, no --episodes: real time, until stopped. Short episodes, so
  // that several pass.
  run.start_up({"--scene", "gibson-small:1", "--robots", "2", "--max-steps", "30", "--rate-hz", "20"});
  ASSERT_TRUE(run.wait([&] { return run.tick && run.tick->step() >= 5; }, 120s)) << run.up_log();
  const std::string domain = std::to_string(run.domain());
  EXPECT_NE(run.up_log().find("real time at 20 Hz, episode after episode until stopped"), std::string::npos)
      << run.up_log();
  EXPECT_NE(run.up_log().find("add a robot:  comap robot add --domain " + domain + "\n"), std::string::npos)
      << run.up_log();
  const std::string first = run.comap({"robot", "add", "--domain", domain, "--id", "early", "--timeout", "30"},
                                      "add-early.log");
  ASSERT_NE(first.find("robot 'early' added"), std::string::npos) << first;
  const std::uint32_t joined_in = run.tick->episode();
  // Two episodes later the fleet still takes robots, and keeps the first.
  ASSERT_TRUE(run.wait([&] { return run.tick->episode() >= joined_in + 2 && run.tick->step() >= 1; }, 120s));
  EXPECT_TRUE(run.alive("early")) << "robots alive in episode " << run.tick->episode();
  const std::string later = run.comap({"robot", "add", "--domain", domain, "--id", "later", "--timeout", "30"},
                                      "add-later.log");
  EXPECT_NE(later.find("robot 'later' added"), std::string::npos) << later;
  EXPECT_TRUE(run.wait([&] { return run.alive("later") && run.alive("early"); }, 60s));
}

TEST(Supervision, AServiceThatCrashesInALoopIsGivenUpOnAfterTheLimit) {
  UpRun run("loop");
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  // An option the planner does not know: it exits at every start.
  setenv("COMAP_UP_EXTRA_ARGS_PLANNER", "--no-such-option", 1);
  run.start_up({"--scene", "gibson-small:1", "--max-restarts", "3"});
  unsetenv("COMAP_UP_EXTRA_ARGS_PLANNER");
  const auto deadline = Clock::now() + 120s;
  while (run.up().running() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  ASSERT_FALSE(run.up().running()) << run.up_log();
  EXPECT_EQ(run.up().exit_code(), 1);
  const std::string log = run.up_log();
  // Immediate, then doubling from the policy's 0.25 s.
  const char* delays[] = {"0.00", "0.25", "0.50"};
  for (int k = 1; k <= 3; ++k)
    EXPECT_TRUE(std::regex_search(log, std::regex("comap up: planner \\(pid [0-9]+\\) exited with code [0-9]+ after "
                                                  "[0-9.]+ s up; restart " + std::to_string(k) + " \\(" +
                                                  std::to_string(k) + " within 60 s\\) after " + delays[k - 1] +
                                                  " s: pid [0-9]+\n")))
        << log;
  EXPECT_TRUE(std::regex_search(log, std::regex("comap up: planner exited 4 times within 60 s \\(the last time: "
                                                "exited with code [0-9]+\\); giving up \\(see .*planner.log\\); "
                                                "stopping the others")))
      << log;
  EXPECT_NE(log.find("comap up: stopped"), std::string::npos) << log;
  EXPECT_NE(read_text(fs::temp_directory_path() / ("comap-up-loop-" + std::to_string(getpid())) / "up/logs/planner.log")
                .find("--no-such-option"),
            std::string::npos);
}

TEST(Supervision, WithNoRestartTheFirstExitStopsEverything) {
  UpRun run("no-restart");
  SCOPED_TRACE("DDS domain " + std::to_string(run.domain()));
  setenv("COMAP_UP_EXTRA_ARGS_PLANNER", "--no-such-option", 1);
  run.start_up({"--scene", "gibson-small:1", "--no-restart"});
  unsetenv("COMAP_UP_EXTRA_ARGS_PLANNER");
  const auto deadline = Clock::now() + 120s;
  while (run.up().running() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  ASSERT_FALSE(run.up().running()) << run.up_log();
  EXPECT_EQ(run.up().exit_code(), 1);
  const std::string log = run.up_log();
  EXPECT_TRUE(std::regex_search(log, std::regex("comap up: planner exited with code [0-9]+ \\(see .*planner.log\\); "
                                                "restarts are off \\(--no-restart\\); stopping the others")))
      << log;
  EXPECT_EQ(log.find("restart 1"), std::string::npos) << log;
}

}  // namespace
}  // namespace comap
