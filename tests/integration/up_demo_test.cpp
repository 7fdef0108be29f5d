// `comap demo` and `comap up` run the same episode for the same scene, seed
// and planner where their modes are the same kind: the demo (over DDS in
// lockstep, and in process) and `comap up --mode lockstep`, all the real
// programs from build/bin. In real time (`comap up`'s default) the steps
// depend on when the answers arrive, so no such promise holds there
// (docs/topics.md).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/simPubSubTypes.h"
#include "services.hpp"
#include "../file_contents.hpp"

namespace comap {
namespace {

namespace fs = std::filesystem;
namespace t = dds::topics;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using testing::read_text;

/// How an episode ended, as each program reports it.
struct Ending {
  int steps{-1};
  double coverage_pct{-1};
  std::string reason;
};

class UpAndDemo : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// `comap demo` with `extra` arguments; its result from results.json.
  Ending demo(const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = {"demo", "--out", (dir_ / name).string(), "--log-level", "warn"};
    args.insert(args.end(), common_.begin(), common_.end());
    args.insert(args.end(), extra.begin(), extra.end());
    const fs::path log = dir_ / (name + ".log");
    cli::ChildProcess p("comap demo", std::string(COMAP_BIN_DIR) + "/comap", args, log.string());
    const auto deadline = Clock::now() + 300s;
    while (p.running() && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
    const int code = p.stop();
    EXPECT_EQ(code, 0) << read_text(log);
    const auto j = nlohmann::json::parse(read_text(dir_ / name / "results.json"));
    const auto& e = j.at("episodes").at(0);
    return {e.at("steps").get<int>(), e.at("coverage_pct").get<double>(), e.at("terminated_by").get<std::string>()};
  }

  /// `comap up --mode lockstep --episodes 1` until the simulator says the episode is done.
  Ending up() {
    auto lease = dds::DomainLease::acquire(1, 200);
    if (!lease) throw std::runtime_error("every DDS domain in 1..200 is held by another test");
    const std::uint32_t domain = lease->domain();
    dds::Participant participant(domain, "up_demo_test");
    dds::Reader<msg::EpisodeStatusPubSubType> episodes(participant, t::kEpisode, t::state_stream());
    std::vector<std::string> args = {"up",     "--domain",   std::to_string(domain), "--out", (dir_ / "up").string(),
                                     "--mode", "lockstep",   "--episodes",           "1",     "--no-restart",
                                     "--log-level", "warn"};
    args.insert(args.end(), common_.begin(), common_.end());
    const fs::path log = dir_ / "up.log";
    cli::ChildProcess p("comap up", std::string(COMAP_BIN_DIR) + "/comap", args, log.string());
    std::optional<msg::EpisodeStatus> done;
    const auto deadline = Clock::now() + 300s;
    while (!done && Clock::now() < deadline && p.running()) {
      while (auto e = episodes.take())
        if (e->done()) done = *e;
      std::this_thread::sleep_for(5ms);
    }
    p.stop(10000ms);
    if (!done) {
      ADD_FAILURE() << "comap up's episode did not end:\n" << read_text(log);
      return {};
    }
    return {static_cast<int>(done->step()), done->coverage_pct(), done->reason()};
  }

  fs::path dir_ = fs::temp_directory_path() / ("comap-up-demo-" + std::to_string(getpid()));
  // A small scene, a whole episode (to its own end), a seed of its own.
  std::vector<std::string> common_ = {"--scene", "gibson-small:2", "--planner", "greedy", "--seed", "4"};
};

TEST_F(UpAndDemo, RunTheSameEpisodeInLockstepAndInProcess) {
  const Ending in_process = demo("demo-inproc", {"--inproc"});
  const Ending over_dds = demo("demo", {});
  const Ending lockstep_up = up();
  std::printf("comap demo --inproc: %d steps, %.6f %% (%s)\ncomap demo: %d steps, %.6f %% (%s)\n"
              "comap up --mode lockstep: %d steps, %.6f %% (%s)\n",
              in_process.steps, in_process.coverage_pct, in_process.reason.c_str(), over_dds.steps,
              over_dds.coverage_pct, over_dds.reason.c_str(), lockstep_up.steps, lockstep_up.coverage_pct,
              lockstep_up.reason.c_str());
  ASSERT_GT(in_process.steps, 0);
  EXPECT_EQ(over_dds.steps, in_process.steps);
  EXPECT_EQ(lockstep_up.steps, in_process.steps);
  EXPECT_EQ(over_dds.coverage_pct, in_process.coverage_pct);
  EXPECT_EQ(lockstep_up.coverage_pct, in_process.coverage_pct);
  EXPECT_EQ(over_dds.reason, in_process.reason);
  EXPECT_EQ(lockstep_up.reason, in_process.reason);
}

// The planning service runs the learned planner (the shipped model) and plans
// what the in-process episode plans.
TEST_F(UpAndDemo, TheNeuralPlannerRunsTheSameEpisodeOverDdsAsInProcess) {
  common_ = {"--scene", "gibson-small:2", "--planner", "neural", "--seed", "4", "--max-steps", "120"};
  const Ending in_process = demo("neural-inproc", {"--inproc"});
  const Ending over_dds = demo("neural", {});
  std::printf("comap demo --planner neural --inproc: %d steps, %.6f %% (%s); over DDS: %d steps, %.6f %% (%s)\n",
              in_process.steps, in_process.coverage_pct, in_process.reason.c_str(), over_dds.steps,
              over_dds.coverage_pct, over_dds.reason.c_str());
  ASSERT_GT(in_process.steps, 0);
  EXPECT_EQ(over_dds.steps, in_process.steps);
  EXPECT_EQ(over_dds.coverage_pct, in_process.coverage_pct);
  EXPECT_EQ(over_dds.reason, in_process.reason);
}

}  // namespace
}  // namespace comap
