// The training service over DDS: comap-trainer and comap-rollout from
// build/bin on a domain of their own. With the same seeds and config the
// learner's weights equal the in-process trainer's bit for bit, also when the
// learner is killed and resumed from its checkpoint; a worker killed mid-round
// costs the round its episodes only, and a worker that joins later gets work
// and a reader that joins later the whole current policy, also during a burst
// of experience. Across hosts (two network namespaces joined by a veth pair),
// the weights are the same.
#include <gtest/gtest.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <torch/torch.h>
#include <unistd.h>

#include <atomic>
#include <csignal>

#include <chrono>
#include <deque>
#include <sstream>
#include <filesystem>
#include <optional>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/neural/model_file.hpp"
#include "comap/plot/learning.hpp"
#include "comap/training/trainer.hpp"
#include "../file_contents.hpp"
#include "../two_hosts.hpp"
#include "services.hpp"

namespace comap {
namespace {

namespace fs = std::filesystem;
namespace t = dds::topics;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using testing::read_text;

const std::vector<std::string> kTiny = {
    "training.scenes=gibson-small:1,gibson-small:2", "training.environments=3", "training.max_steps=50",
    "training.epochs=1", "training.minibatches=2", "training.torch_threads=1", "training.updates=3",
    "training.checkpoint_every=1", "seed=5"};

Config tiny_config() {
  Config c;
  for (const auto& o : kTiny) apply_override(c, o);
  return c;
}

std::vector<std::string> with_sets(std::vector<std::string> args, const std::vector<std::string>& sets) {
  for (const auto& s : sets) args.push_back("--set"), args.push_back(s);
  return args;
}

void expect_same_weights(const fs::path& a, const fs::path& b) {
  training::TrainerOptions oa, ob;
  oa.config = ob.config = training::resumed_config(a, {});
  oa.run_dir = a;
  ob.run_dir = b;
  auto ta = training::Trainer::resume(oa), tb = training::Trainer::resume(ob);
  EXPECT_EQ(ta->updates_done(), tb->updates_done());
  const auto pa = ta->actor()->named_parameters(), pb = tb->actor()->named_parameters();
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << "actor " << p.key();
  const auto ca = ta->critic()->named_parameters(), cb = tb->critic()->named_parameters();
  for (const auto& p : ca) EXPECT_TRUE(torch::equal(p.value(), cb[p.key()])) << "critic " << p.key();
}

/// The "episodes" column of a learning log (log.csv's second).
std::vector<int> episodes_column(const std::string& csv) {
  std::istringstream in(read_text(csv));
  std::string line;
  std::vector<int> out;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) out.push_back(std::atoi(line.substr(line.find(',') + 1).c_str()));
  return out;
}

class TrainingOverDds : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("comap-training-test-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    lease_ = dds::DomainLease::acquire(150, 199);
    ASSERT_TRUE(lease_) << "no free DDS domain in [150, 199]";
    domain_ = std::to_string(lease_->domain());
  }
  void TearDown() override {
    processes_.clear();  // stops them
    if (!HasFailure()) fs::remove_all(dir_);
    else std::fprintf(stderr, "logs kept in %s\n", dir_.c_str());
  }

  cli::ChildProcess& start(const std::string& name, const std::string& program, std::vector<std::string> args) {
    args.insert(args.begin(), {"--domain", domain_, "--profile", COMAP_LOOPBACK_PROFILE});
    processes_.emplace_back(name, std::string(COMAP_BIN_DIR) + "/" + program, args, (dir_ / (name + ".log")).string());
    return processes_.back();
  }
  cli::ChildProcess& learner(const std::string& run, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"--out", (dir_ / run).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return start("trainer-" + std::to_string(processes_.size()), "comap-trainer", with_sets(args, kTiny));
  }
  cli::ChildProcess& worker(const std::string& id) { return start(id, "comap-rollout", {"--id", id}); }

  /// Waits for `p` to exit (at most `limit`: a hang guard, not a timing); its exit code.
  static int wait_exit(cli::ChildProcess& p, std::chrono::seconds limit = 300s) {
    const auto until = Clock::now() + limit;
    while (p.running() && Clock::now() < until) std::this_thread::sleep_for(50ms);
    if (p.running()) {
      ADD_FAILURE() << p.name() << " still runs after " << limit.count() << " s";
      p.kill_hard();
    }
    return p.exit_code();
  }

  /// The in-process trainer's run of the same config.
  fs::path in_process(const std::string& run) {
    training::TrainerOptions o;
    o.config = tiny_config();
    o.run_dir = dir_ / run;
    training::Trainer::start(o)->run();
    return o.run_dir;
  }

  fs::path dir_;
  std::optional<dds::DomainLease> lease_;
  std::string domain_;
  std::deque<cli::ChildProcess> processes_;
};

TEST_F(TrainingOverDds, TheLearnerOverDdsGivesTheInProcessTrainersWeights) {
  auto& l = learner("dds", {"--min-workers", "2"});
  // While it waits for its workers, `comap status --expect trainer` (the
  // manifests' liveness probe) sees it on services/health; then the same
  // for the workers.
  cli::ChildProcess probe("probe", std::string(COMAP_BIN_DIR) + "/comap",
                          {"status", "--domain", domain_, "--profile", COMAP_LOOPBACK_PROFILE, "--wait", "30", "--expect",
                           "trainer"},
                          (dir_ / "probe.log").string());
  ASSERT_EQ(wait_exit(probe), 0) << read_text(dir_ / "probe.log");
  EXPECT_NE(read_text(dir_ / "probe.log").find("trainer "), std::string::npos) << read_text(dir_ / "probe.log");
  worker("w1");
  worker("w2");
  cli::ChildProcess workers_probe("workers probe", std::string(COMAP_BIN_DIR) + "/comap",
                                  {"status", "--domain", domain_, "--profile", COMAP_LOOPBACK_PROFILE, "--wait", "30",
                                   "--expect", "worker-w1", "--expect", "worker-w2"},
                                  (dir_ / "workers-probe.log").string());
  ASSERT_EQ(wait_exit(workers_probe), 0) << read_text(dir_ / "workers-probe.log");
  ASSERT_EQ(wait_exit(l), 0) << read_text(l.log_path());
  const std::string log = read_text(l.log_path());
  EXPECT_NE(log.find("round 1: 3 episodes to 2 worker(s) (w1, w2)"), std::string::npos) << log;
  EXPECT_NE(log.find("3 updates done"), std::string::npos) << log;
  expect_same_weights(dir_ / "dds", in_process("inproc"));
  // The same learning log, but for the timings.
  const auto a = plot::read_learning_log((dir_ / "dds" / "log.csv").string()).rows;
  const auto b = plot::read_learning_log((dir_ / "inproc" / "log.csv").string()).rows;
  ASSERT_EQ(a.size(), 3U);
  ASSERT_EQ(b.size(), 3U);
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].episode_return, b[k].episode_return);
    EXPECT_EQ(a[k].steps, b[k].steps);
    EXPECT_EQ(a[k].policy_loss, b[k].policy_loss);
    EXPECT_EQ(a[k].value_loss, b[k].value_loss);
  }
}

TEST_F(TrainingOverDds, AKilledLearnerResumesAndTheWorkersCarryOn) {
  worker("w1");
  worker("w2");
  auto& first = learner("dds", {"--min-workers", "2"});
  // Killed once its first checkpoint is there (checkpoint_every 1).
  const auto until = Clock::now() + 300s;
  while (!fs::exists(dir_ / "dds" / "checkpoint.pt") && first.running() && Clock::now() < until)
    std::this_thread::sleep_for(20ms);
  first.kill_hard();
  std::vector<std::string> args = {"--resume", (dir_ / "dds").string(), "--min-workers", "2"};
  auto& again = start("trainer-again", "comap-trainer", args);
  ASSERT_EQ(wait_exit(again), 0) << read_text(again.log_path());
  EXPECT_NE(read_text(again.log_path()).find("resuming"), std::string::npos);
  expect_same_weights(dir_ / "dds", in_process("inproc"));
}

TEST_F(TrainingOverDds, AWorkerKilledMidRoundCostsItsEpisodesAndALateOneGetsWork) {
  dds::Participant participant(lease_->domain(), "test", COMAP_LOOPBACK_PROFILE);
  dds::Reader<msg::TrainingStatusPubSubType> status(participant, t::kTrainingStatus, t::training_round());
  worker("w1");
  auto& doomed = worker("w2");
  auto& l = learner("dds", {"--min-workers", "2", "--worker-lease", "1.5"});
  // w2 dies once round 1 is given out: its episode never comes.
  bool given = false;
  const auto until = Clock::now() + 300s;
  while (!given && l.running() && Clock::now() < until) {
    given = read_text(l.log_path()).find("round 1: 3 episodes to 2 worker(s) (w1, w2)") != std::string::npos;
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(given) << read_text(l.log_path());
  doomed.kill_hard();
  worker("w3");
  // A reader that joins while the rounds run gets the whole current policy at once.
  dds::Reader<msg::PolicyUpdatePubSubType> late(participant, t::kPolicy, t::policy());
  const auto policy = late.take(60s);
  ASSERT_TRUE(policy) << "no policy for a late reader";
  EXPECT_GE(policy->version(), 1U);
  neural::Actor actor{neural::ActorConfig{}};
  EXPECT_NO_THROW(neural::load_actor(actor, policy->model(), "the late reader's policy"));
  ASSERT_EQ(wait_exit(l), 0) << read_text(l.log_path());
  const std::string log = read_text(l.log_path());
  EXPECT_NE(log.find("round 1: worker 'w2' went silent; its 1 episode(s) are lost to this round"), std::string::npos)
      << log;
  EXPECT_NE(log.find("round 1: learning from 2 of 3 episodes"), std::string::npos) << log;
  EXPECT_NE(log.find("(w1, w3)"), std::string::npos) << "w3 never got work:\n" << log;
  EXPECT_NE(log.find("3 updates done"), std::string::npos) << log;
  std::optional<msg::TrainingStatus> last;
  while (auto s = status.take()) last = *s;
  ASSERT_TRUE(last);
  EXPECT_EQ(last->state(), "done");
  EXPECT_EQ(last->update(), 3U);
  EXPECT_EQ(last->lost_episodes(), 1U);
  EXPECT_EQ(episodes_column((dir_ / "dds" / "log.csv").string()), (std::vector<int>{2, 3, 3}));
}

TEST_F(TrainingOverDds, AStuckWorkerCostsTheRoundAtMostTheTimeout) {
  worker("w1");
  auto& stuck = worker("w2");
  // A lease far beyond the timeout: w2 stays on the roster while it is stopped.
  auto& l = learner("dds", {"--min-workers", "2", "--worker-lease", "100", "--round-timeout", "4"});
  const auto until = Clock::now() + 300s;
  auto wait_for = [&](const std::string& line) {
    while (l.running() && Clock::now() < until) {
      if (read_text(l.log_path()).find(line) != std::string::npos) return true;
      std::this_thread::sleep_for(5ms);
    }
    return false;
  };
  ASSERT_TRUE(wait_for("round 1: 3 episodes to 2 worker(s) (w1, w2)")) << read_text(l.log_path());
  ::kill(stuck.pid(), SIGSTOP);
  ASSERT_TRUE(wait_for("round 1: timed out after 4 s; 1 episode(s) of w2 lost to this round")) << read_text(l.log_path());
  ::kill(stuck.pid(), SIGCONT);
  ASSERT_EQ(wait_exit(l), 0) << read_text(l.log_path());
  EXPECT_NE(read_text(l.log_path()).find("3 updates done"), std::string::npos);
  EXPECT_EQ(episodes_column((dir_ / "dds" / "log.csv").string()).front(), 2);
}

// The learner on one host, its two workers on another: network namespaces
// of this test's own joined by a veth pair, and deploy/profiles/lan.xml
// (multicast discovery, UDP, no shared memory). The weights are the
// in-process trainer's, and every round's policy crossed the link to both.
TEST_F(TrainingOverDds, ALearnerAndItsWorkersOnTwoHostsGiveTheInProcessTrainersWeights) {
  std::string why_not;
  const auto hosts = testing::TwoHosts::create(why_not);
  if (!hosts) GTEST_SKIP() << "cannot make two hosts here: " << why_not;
  auto on = [&](int host, const std::string& name, const std::string& program,
                std::vector<std::string> args) -> cli::ChildProcess& {
    std::vector<std::string> argv = hosts->on(host);
    argv.insert(argv.end(),
                {std::string(COMAP_BIN_DIR) + "/" + program, "--domain", domain_, "--profile", COMAP_LAN_PROFILE});
    argv.insert(argv.end(), args.begin(), args.end());
    processes_.emplace_back(name, testing::TwoHosts::ip_program(), argv, (dir_ / (name + ".log")).string());
    return processes_.back();
  };
  on(1, "w1", "comap-rollout", {"--id", "w1"});
  on(1, "w2", "comap-rollout", {"--id", "w2"});
  auto& l = on(0, "trainer", "comap-trainer", with_sets({"--out", (dir_ / "lan").string(), "--min-workers", "2"}, kTiny));
  ASSERT_EQ(wait_exit(l), 0) << read_text(l.log_path());
  const std::string log = read_text(l.log_path());
  EXPECT_NE(log.find("round 1: 3 episodes to 2 worker(s) (w1, w2)"), std::string::npos) << log;
  EXPECT_NE(log.find("3 updates done"), std::string::npos) << log;
  const std::uint64_t policy_bytes = fs::file_size(dir_ / "lan" / "model.pt");
  EXPECT_GT(hosts->bytes_sent(0), 3 * 2 * policy_bytes) << "the three rounds' policies did not all cross the link";
  processes_.clear();  // the workers, before their host goes
  expect_same_weights(dir_ / "lan", in_process("inproc"));
}

// A late reader of train/policy gets the whole current policy (the shipped
// model file, 1.15 MB: 18 UDP fragments) also while a burst of experience
// runs into the learner's participant, as in a round: five late readers in a
// row, each byte for byte. Fast DDS's intra-process delivery is off, so the
// samples cross the loopback profile's UDP as between processes.
TEST(PolicyOnTheWire, ALateReaderGetsTheWholePolicyDuringAnExperienceBurst) {
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  auto lease = dds::DomainLease::acquire(150, 199);
  ASSERT_TRUE(lease) << "no free DDS domain in [150, 199]";
  dds::Participant learner(lease->domain(), "learner", COMAP_LOOPBACK_PROFILE);
  dds::Participant worker(lease->domain(), "worker", COMAP_LOOPBACK_PROFILE);
  dds::Writer<msg::PolicyUpdatePubSubType> policy_w(learner, t::kPolicy, t::policy());
  dds::Reader<msg::ExperienceBatchPubSubType> experience_r(learner, t::kExperience, t::experience());
  dds::Writer<msg::ExperienceBatchPubSubType> experience_w(worker, t::kExperience, t::experience());
  ASSERT_TRUE(experience_w.wait_for_readers(1, 20s));

  msg::PolicyUpdate policy;
  policy.version(7);
  policy.architecture("any");
  policy.model(testing::read_bytes(COMAP_SHIPPED_MODEL));
  ASSERT_GT(policy.model().size(), 1'000'000U);
  ASSERT_TRUE(policy_w.write(policy));

  std::atomic<bool> stop{false};
  std::atomic<long> taken{0};
  std::thread burst([&] {
    msg::ExperienceBatch batch;
    batch.worker_id("burst");
    batch.payload(std::vector<std::uint8_t>(80'000, 0x5a));
    while (!stop) {
      batch.slot(batch.slot() + 1);
      experience_w.write(batch);
      while (experience_r.take()) ++taken;
    }
  });
  for (int k = 0; k < 5; ++k) {
    dds::Participant late(lease->domain(), "late-" + std::to_string(k), COMAP_LOOPBACK_PROFILE);
    dds::Reader<msg::PolicyUpdatePubSubType> reader(late, t::kPolicy, t::policy());
    const auto got = reader.take(60s);  // a hang guard, not a timing
    ASSERT_TRUE(got) << "late reader " << k << " got no policy";
    EXPECT_EQ(got->version(), 7U);
    EXPECT_TRUE(got->model() == policy.model()) << "late reader " << k << " got " << got->model().size() << " bytes";
  }
  stop = true;
  burst.join();
  EXPECT_GT(taken.load(), 100) << "the burst did not run";
}

}  // namespace
}  // namespace comap
