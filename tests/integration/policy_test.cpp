// A policy pushed on train/policy to a running fleet: `comap up` in lockstep
// with the learned planner, the real programs from build/bin. The planner
// refuses data that is no model (and keeps its policy), takes a newer model
// between two steps, and the run equals, step for step, an in-process episode
// whose planner swaps to that model at the cycle the planner reported.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/episode/episode.hpp"
#include "comap/episode/eval.hpp"
#include "comap/msg/healthPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/neural/model_file.hpp"
#include "comap/neural/planner.hpp"
#include "../file_contents.hpp"
#include "services.hpp"

namespace comap {
namespace {

namespace fs = std::filesystem;
namespace t = dds::topics;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using testing::read_bytes;
using testing::read_text;

/// Plans with `before` until cycle `swap`, then with `after`: the in-process
/// twin of a planner that took a new policy at that cycle.
class SwappingPlanner final : public planning::GlobalPlanner {
 public:
  SwappingPlanner(std::shared_ptr<const neural::NeuralPlanner> before, std::shared_ptr<const neural::NeuralPlanner> after,
                  int swap)
      : before_(std::move(before)), after_(std::move(after)), swap_(swap) {}
  std::string name() const override { return "neural"; }
  planning::Assignment plan(const planning::PlanningInput& in) const override {
    return (in.cycle < swap_ ? before_ : after_)->plan(in);
  }
  float field_horizon_m() const override { return before_->field_horizon_m(); }

 private:
  std::shared_ptr<const neural::NeuralPlanner> before_, after_;
  int swap_;
};

struct Ending {
  int steps{-1};
  double coverage_pct{-1};
  std::string reason;
};

Ending in_process(const std::string& scene, const Config& config, std::shared_ptr<const planning::GlobalPlanner> planner,
                  int max_steps) {
  episode::EpisodeOptions o;
  o.config = config;
  o.planner = std::move(planner);
  o.max_steps = max_steps;
  episode::Episode ep(episode::resolve_scene(scene, config).build(), o);
  const auto r = ep.run();
  return {r.steps, r.coverage_pct, r.terminated_by};
}

/// Each test: a directory of its own with a seeded model other than the
/// shipped one, a DDS domain of its own, a writer on train/policy and a
/// reader of plan/status, and `comap up` in lockstep with the learned planner.
class PolicyPush : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("comap-policy-test-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    torch::manual_seed(3);  // another policy than the shipped one: seeded weights
    neural::save_actor(neural::Actor{}, dir_ / "other.pt");
    lease_ = dds::DomainLease::acquire(1, 200);
    ASSERT_TRUE(lease_) << "every DDS domain in 1..200 is held by another test";
    participant_.emplace(lease_->domain(), "policy_test");
    policy_.emplace(*participant_, t::kPolicy, t::policy());
    statuses_.emplace(*participant_, t::kPlannerStatus, t::steps());
  }
  void TearDown() override { fs::remove_all(dir_); }

  static msg::PolicyUpdate update(std::uint32_t version, std::vector<std::uint8_t> model, const std::string& origin) {
    msg::PolicyUpdate u;
    u.version(version);
    u.architecture(neural::ActorConfig{}.architecture());
    u.model(std::move(model));
    u.origin(origin);
    return u;
  }

  cli::ChildProcess up(const std::string& scene, int max_steps) const {
    const std::vector<std::string> args = {
        "up",       "--domain", std::to_string(lease_->domain()), "--out", (dir_ / "up").string(), "--mode", "lockstep",
        "--episodes", "1", "--no-restart", "--scene", scene, "--planner", "neural", "--seed", "4",
        "--max-steps", std::to_string(max_steps), "--log-level", "info"};
    return cli::ChildProcess("comap up", std::string(COMAP_BIN_DIR) + "/comap", args, (dir_ / "up.log").string());
  }
  std::string planner_log() const { return read_text(dir_ / "up/logs/planner.log"); }

  fs::path dir_;
  std::optional<dds::DomainLease> lease_;
  std::optional<dds::Participant> participant_;
  std::optional<dds::Writer<msg::PolicyUpdatePubSubType>> policy_;
  std::optional<dds::Reader<msg::PlannerStatusPubSubType>> statuses_;
};

TEST_F(PolicyPush, APlannerTakesANewerPolicyBetweenStepsAndTheRunEqualsAnInProcessSwap) {
  dds::Reader<msg::EpisodeStatusPubSubType> episodes(*participant_, t::kEpisode, t::state_stream());
  dds::Reader<msg::ServiceHealthPubSubType> health(*participant_, t::kHealth, t::presence());
  // A large building, so that the lockstep run lasts well past discovery:
  // on a fast machine a middle one's 400 steps were over in half a second.
  constexpr int kMaxSteps = 1000;
  const std::string scene = "mp3d-large:1";
  cli::ChildProcess fleet = up(scene, kMaxSteps);
  // The right architecture, but no model file; then a model.
  const msg::PolicyUpdate garbage = update(1, std::vector<std::uint8_t>(4096, 0x2a), "policy_test garbage");
  const msg::PolicyUpdate newer = update(2, read_bytes(dir_ / "other.pt"), "policy_test other.pt");

  std::optional<msg::EpisodeStatus> done;
  bool sent_garbage = false, sent_newer = false;
  int swap_cycle = -1, last_version = 0;
  std::uint32_t garbage_step = 0;
  std::uint64_t refused = 0;
  const auto deadline = Clock::now() + 300s;
  while (!done && Clock::now() < deadline && fleet.running()) {
    while (auto s = statuses_->take()) {
      if (!sent_garbage && s->step() >= 30) sent_garbage = policy_->write(garbage), garbage_step = s->step();
      // Only once the garbage was refused: train/policy keeps one sample, so a
      // newer one written before the planner took the garbage would replace it.
      if (sent_garbage && !sent_newer && refused >= 1 && s->step() >= garbage_step + 30)
        sent_newer = policy_->write(newer);
      EXPECT_GE(s->policy_version(), static_cast<std::uint32_t>(last_version)) << "step " << s->step();
      last_version = static_cast<int>(s->policy_version());
      if (s->policy_version() == 2) swap_cycle = static_cast<int>(s->policy_since_cycle());
      if (!sent_newer) {
        EXPECT_EQ(s->policy_version(), 0u) << "step " << s->step() << ": the garbage was taken";
      }
    }
    while (auto h = health.take()) {
      if (h->service() != "planner") continue;
      for (const auto& r : h->rejections())
        if (r.reason() == "refused") refused = r.count();
    }
    while (auto e = episodes.take())
      if (e->done()) done = *e;
    std::this_thread::sleep_for(2ms);
  }
  fleet.stop(10000ms);
  ASSERT_TRUE(done) << "comap up's episode did not end:\n" << read_text(dir_ / "up.log") << planner_log();
  ASSERT_TRUE(sent_newer) << "the episode ended before the policy was sent (garbage sent: " << sent_garbage
                          << ", refused: " << refused << ")\n" << planner_log();
  ASSERT_GT(swap_cycle, 0) << planner_log();
  EXPECT_GE(refused, 1u) << "the garbage policy was not refused:\n" << planner_log();

  const Config config = load_config((dir_ / "up/config.yaml").string());
  neural::NeuralPlannerOptions shipped = neural::NeuralPlannerOptions::from(config);
  neural::NeuralPlannerOptions pushed = shipped;
  pushed.model = dir_ / "other.pt";
  auto before = std::make_shared<const neural::NeuralPlanner>(shipped);
  auto after = std::make_shared<const neural::NeuralPlanner>(pushed);
  const Ending swapped = in_process(scene, config, std::make_shared<SwappingPlanner>(before, after, swap_cycle), kMaxSteps);
  const Ending kept = in_process(scene, config, before, kMaxSteps);
  std::printf("over DDS: %u steps, %.6f %%, the pushed policy from cycle %d; in process swapping there: %d steps, "
              "%.6f %%; never swapping: %d steps, %.6f %%\n",
              done->step(), done->coverage_pct(), swap_cycle, swapped.steps, swapped.coverage_pct, kept.steps,
              kept.coverage_pct);
  EXPECT_EQ(static_cast<int>(done->step()), swapped.steps);
  EXPECT_EQ(done->coverage_pct(), swapped.coverage_pct);
  EXPECT_EQ(done->reason(), swapped.reason);
  // Or the swap changed nothing, and the equality above would show nothing.
  EXPECT_TRUE(kept.steps != swapped.steps || kept.coverage_pct != swapped.coverage_pct);
}

// A planner that starts after the policy was published gets it (transient
// local) without a new publication: its plan/status names the version. Until
// discovery has delivered it, the planner plans with its model file: in runs
// here it planned with the policy from cycle 0, 1 or 4, and once, under the
// whole suite's load, only from cycle 6, when gibson-small:2's lockstep
// episode had already ended (99 steps in 0.44 s). So the episode is a long
// one, stopped as soon as the policy is in use.
TEST_F(PolicyPush, APlannerStartedLaterGetsTheCurrentPolicy) {
  ASSERT_TRUE(policy_->write(update(5, read_bytes(dir_ / "other.pt"), "policy_test, published before the planner started")));
  cli::ChildProcess fleet = up("gibson-large:1", 2000);
  std::optional<msg::PlannerStatus> first_with_it;
  bool ended = false;  // the planner's episode, without the policy
  const auto deadline = Clock::now() + 120s;
  while (!first_with_it && !ended && Clock::now() < deadline && fleet.running()) {
    while (auto s = statuses_->take()) {
      if (s->policy_version() == 5 && !first_with_it) first_with_it = *s;
      ended = ended || s->done();
    }
    std::this_thread::sleep_for(2ms);
  }
  fleet.stop(10000ms);
  ASSERT_TRUE(first_with_it) << "the planner never planned with the policy published before it started:\n"
                             << planner_log();
  std::printf("the late planner plans with version 5 from cycle %u (first seen at step %u)\n",
              first_with_it->policy_since_cycle(), first_with_it->step());
}

}  // namespace
}  // namespace comap
