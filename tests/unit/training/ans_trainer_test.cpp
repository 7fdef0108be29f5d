// The ANS baseline's trainer on the smallest generated scene: a run stopped
// and resumed continues bit for bit, writes the run's files with a model the
// planner "ans-cen" loads, and refuses what it cannot train.
#include "comap/training/ans_trainer.hpp"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>

#include "comap/core/result.hpp"
#include "comap/plot/learning.hpp"

namespace comap::training {
namespace {

namespace fs = std::filesystem;

class AnsTrainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("comap_ans_trainer_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  TrainerOptions options(const std::string& run) const {
    TrainerOptions o;
    Config& c = o.config;
    c.seed = 3;
    c.training.policy = "ans-cen";
    c.training.scenes = "gibson-small:1";
    c.training.environments = 2;
    c.training.max_steps = 60;
    c.training.epochs = 2;
    c.training.minibatches = 2;
    c.training.torch_threads = 1;
    c.training.updates = 2;
    o.run_dir = dir_ / run;
    return o;
  }

  void expect_resumed_bit_for_bit(const std::string& policy);

  fs::path dir_;
};

void expect_same_parameters(torch::nn::Module& a, torch::nn::Module& b) {
  const auto pa = a.named_parameters(), pb = b.named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
}

void AnsTrainerTest::expect_resumed_bit_for_bit(const std::string& policy) {
  const auto options = [&](const std::string& run) {
    TrainerOptions o = this->options(run);
    o.config.training.policy = policy;
    return o;
  };
  auto straight = AnsTrainer::start(options("straight"));
  straight->update();
  const UpdateRecord second = straight->update();
  EXPECT_GT(second.decisions, 0);
  EXPECT_GT(second.env_steps, 0);

  {
    auto first_half = start_training(options("resumed"));
    first_half->update();
    first_half->save_checkpoint();
  }
  auto resumed = AnsTrainer::resume(options("resumed"));
  EXPECT_EQ(resumed->updates_done(), 1);
  const UpdateRecord again = resumed->update();
  EXPECT_EQ(again.env_steps, second.env_steps);
  EXPECT_EQ(again.decisions, second.decisions);
  EXPECT_EQ(again.episode_return, second.episode_return);
  EXPECT_EQ(again.policy_loss, second.policy_loss);
  EXPECT_EQ(again.value_loss, second.value_loss);
  expect_same_parameters(*straight->network(), *resumed->network());
  // A trained update moved the weights away from a fresh network's.
  torch::manual_seed(3);
  neural::AnsNetwork fresh;
  EXPECT_FALSE(torch::equal(fresh->named_parameters()["mean.weight"], straight->network()->named_parameters()["mean.weight"]));
}

TEST_F(AnsTrainerTest, AResumedRunContinuesBitForBit) { expect_resumed_bit_for_bit("ans-cen"); }

// Each robot on its own map, the horizon cutting the episodes (their value
// bootstrapped from every robot's own last input).
TEST_F(AnsTrainerTest, ADecentralisedRunTrainsAndResumesBitForBit) { expect_resumed_bit_for_bit("ans-decen"); }

TEST_F(AnsTrainerTest, ARunWritesItsFilesAndItsModelPlans) {
  auto t = start_training(options("run"));
  t->run();
  EXPECT_EQ(t->updates_done(), 2);
  const fs::path run = dir_ / "run";
  for (const char* f : {"config.yaml", "log.csv", "log.jsonl", "model.pt", "checkpoint.pt"})
    EXPECT_TRUE(fs::exists(run / f)) << f;
  EXPECT_EQ(load_config((run / "config.yaml").string()).training.policy, "ans-cen");
  const auto log = plot::read_learning_log((run / "log.csv").string());
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_GT(log.rows[0].steps, 0);
  neural::AnsNetwork loaded = neural::read_ans_network(run / "model.pt");
  expect_same_parameters(*loaded, *dynamic_cast<AnsTrainer&>(*t).network());

  // A new run from that model starts from its weights.
  auto warm = options("warm");
  warm.warm_start = run / "model.pt";
  auto w = AnsTrainer::start(warm);
  expect_same_parameters(*w->network(), *loaded);
}

TEST_F(AnsTrainerTest, ItRefusesATeacherAndTheNeuralLearnerRefusesIt) {
  auto taught = options("taught");
  taught.config.training.teacher = "coscan";
  EXPECT_THROW((void)AnsTrainer::start(taught), Exception);
  try {
    (void)Trainer::start(options("neural"));
    FAIL() << "the neural learner took an ANS run";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("ans-cen"), std::string::npos) << e.what();
  }
  // A neural run's checkpoint is no ANS checkpoint.
  auto neural = options("neural_run");
  neural.config.training.policy = "neural";
  neural.config.training.updates = 0;
  start_training(neural)->run();
  auto into = options("into");
  into.warm_start = dir_ / "neural_run" / "checkpoint.pt";
  EXPECT_THROW((void)AnsTrainer::start(into), Exception);
}

}  // namespace
}  // namespace comap::training
