// The trainer on a small generated scene: a run stopped and resumed from its
// checkpoint continues bit for bit, its files are there and readable, a bad
// checkpoint is named, the critic's input fits any map, and a short training
// (PPO, and imitation) makes a policy better than the untrained one.
#include "comap/training/trainer.hpp"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "comap/core/result.hpp"
#include "comap/episode/episode.hpp"
#include "comap/neural/model_file.hpp"
#include "comap/neural/planner.hpp"
#include "comap/sim/scene_source.hpp"
#include "comap/plot/learning.hpp"

namespace comap::training {
namespace {

namespace fs = std::filesystem;

class TrainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("comap_trainer_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Two short episodes an update on the smallest scene, one thread for libtorch.
  static Config tiny() {
    Config c;
    c.seed = 3;
    c.training.scenes = "gibson-small:1";
    c.training.environments = 2;
    c.training.max_steps = 60;
    c.training.epochs = 2;
    c.training.minibatches = 2;
    c.training.torch_threads = 1;
    c.training.updates = 2;
    return c;
  }
  TrainerOptions options(const std::string& run) const {
    TrainerOptions o;
    o.config = tiny();
    o.run_dir = dir_ / run;
    return o;
  }

  fs::path dir_;
};

void expect_same_parameters(torch::nn::Module& a, torch::nn::Module& b) {
  const auto pa = a.named_parameters(), pb = b.named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
}

TEST_F(TrainerTest, AResumedRunContinuesBitForBit) {
  auto straight = Trainer::start(options("straight"));
  straight->update();
  const UpdateRecord second = straight->update();

  {
    auto first_half = Trainer::start(options("resumed"));
    first_half->update();
    first_half->save_checkpoint();
  }
  auto resumed = Trainer::resume(options("resumed"));
  EXPECT_EQ(resumed->updates_done(), 1);
  const UpdateRecord again = resumed->update();

  EXPECT_EQ(again.env_steps, second.env_steps);
  EXPECT_EQ(again.decisions, second.decisions);
  EXPECT_EQ(again.episode_return, second.episode_return);
  EXPECT_EQ(again.policy_loss, second.policy_loss);
  EXPECT_EQ(again.value_loss, second.value_loss);
  EXPECT_EQ(again.total_env_steps, second.total_env_steps);
  expect_same_parameters(*straight->actor(), *resumed->actor());
  expect_same_parameters(*straight->critic(), *resumed->critic());
}

// The update scores its minibatch in chunks of graphs sorted by size: the
// first step of a round (one minibatch, larger than a chunk, of graphs of
// many sizes) must score each sample's own action at the log-probability its
// rollout gave it, ratio 1, none clipped. A sample scored against another's
// action or log-probability would leave [0.8, 1.2] (the mean KL alone would
// not tell: it is the same for any order).
TEST_F(TrainerTest, TheUpdatesFirstStepScoresEverySampleAtItsRolloutsLogProbability) {
  auto o = options("chunks");
  o.config.training.max_steps = 300;
  o.config.planning.global_period_steps = 10;
  o.config.training.epochs = 1;
  o.config.training.minibatches = 1;
  auto t = Trainer::start(o);
  const UpdateRecord r = t->update();
  ASSERT_GT(r.decisions, 40) << "a round too small to span several chunks";
  EXPECT_EQ(r.clip_fraction, 0.0);
  EXPECT_NEAR(r.approx_kl, 0.0, 1e-5);
}

TEST_F(TrainerTest, ARunWritesItsConfigLogsModelAndCheckpoint) {
  auto t = Trainer::start(options("run"));
  t->run();
  EXPECT_EQ(t->updates_done(), 2);
  const fs::path run = dir_ / "run";
  for (const char* f : {"config.yaml", "log.csv", "log.jsonl", "model.pt", "checkpoint.pt"})
    EXPECT_TRUE(fs::exists(run / f)) << f;
  EXPECT_EQ(load_config((run / "config.yaml").string()).training.scenes, "gibson-small:1");
  const auto log = plot::read_learning_log((run / "log.csv").string());
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_EQ(log.rows[1].update, 2);
  EXPECT_GT(log.rows[0].steps, 0);
  neural::Actor loaded;
  neural::load_actor(loaded, run / "model.pt");
  expect_same_parameters(*loaded, *t->actor());
  // A new run refuses a directory that holds one.
  try {
    (void)Trainer::start(options("run"));
    FAIL() << "no exception";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kAlreadyExists);
  }
}

TEST_F(TrainerTest, ANewRunStartsFromAModelOrFromAnotherRunsCheckpoint) {
  auto first = options("first");
  first.config.training.updates = 1;
  auto t = Trainer::start(first);
  t->run();

  auto from_checkpoint = options("from_checkpoint");
  from_checkpoint.warm_start = dir_ / "first" / "checkpoint.pt";
  auto c = Trainer::start(from_checkpoint);
  expect_same_parameters(*c->actor(), *t->actor());
  expect_same_parameters(*c->critic(), *t->critic());
  EXPECT_EQ(c->updates_done(), 0) << "a new run: its own counters";

  auto from_model = options("from_model");
  from_model.warm_start = dir_ / "first" / "model.pt";
  auto m = Trainer::start(from_model);
  expect_same_parameters(*m->actor(), *t->actor());
  auto fresh = Trainer::start(options("fresh"));
  expect_same_parameters(*m->critic(), *fresh->critic());  // a model file has no critic: it starts as a new run's

  auto neither = options("neither");
  neither.warm_start = dir_ / "first" / "log.csv";
  try {
    (void)Trainer::start(neither);
    FAIL() << "no exception";
  } catch (const Exception& e) {
    EXPECT_NE(std::string(e.what()).find("log.csv"), std::string::npos) << e.what();
  }
}

/// One episode of the planner "neural" with `actor` (deterministic or
/// sampled), by default on a scene the training never saw.
episode::EpisodeResult evaluate(neural::Actor actor, const Config& config, bool sample,
                                const std::string& scene = "gibson-middle:2", std::uint64_t seed = 7) {
  episode::EpisodeOptions eo;
  eo.config = config;
  eo.config.seed = seed;
  auto options = neural::NeuralPlannerOptions::from(eo.config);
  options.sample = sample;
  eo.planner = std::make_shared<neural::NeuralPlanner>(actor, options);
  eo.max_steps = 500;
  episode::Episode e(sim::resolve_scene(scene, config).build(), eo);
  return e.run();
}

// PPO alone, no teacher: twenty updates of two 200-step episodes on the
// smallest scene (under a minute here). The policy it samples then explores
// that scene sooner than the untrained one samples it, whose choices are
// near uniform (9.6 nats of entropy at the first update, 7.0 at the last):
// a random policy. On this machine (28 s), 3 robots, seeds 1-3: 365, 290,
// 454 steps untrained against 297, 296, 247 trained, 99.5-99.9 % coverage
// each, the same in every run. (The deterministic assignment gains nothing
// yet at this budget: `comap eval` of the same run's model gave 154, 222,
// 212 steps untrained against 138, 245, 207.)
TEST_F(TrainerTest, AShortPpoTrainingOnATinySceneBeatsARandomPolicyThere) {
  auto o = options("ppo");
  o.config.training.max_steps = 200;
  o.config.training.updates = 20;
  o.config.training.epochs = 4;
  auto t = Trainer::start(o);
  neural::Actor untrained{neural::ActorConfig{}};
  neural::save_actor(t->actor(), dir_ / "untrained.pt");
  neural::load_actor(untrained, dir_ / "untrained.pt");
  t->run();
  int before = 0, after = 0;
  for (const std::uint64_t seed : {1, 2, 3}) {
    const auto b = evaluate(untrained, o.config, /*sample=*/true, "gibson-small:1", seed);
    const auto a = evaluate(t->actor(), o.config, /*sample=*/true, "gibson-small:1", seed);
    std::printf("seed %d: untrained %.1f %% in %d steps, trained %.1f %% in %d steps\n", static_cast<int>(seed),
                b.coverage_pct, b.steps, a.coverage_pct, a.steps);
    EXPECT_GE(a.coverage_pct, b.coverage_pct - 0.5) << "seed " << seed;
    before += b.steps, after += a.steps;
  }
  EXPECT_LT(after, before) << "the trained policy took " << after << " steps over the three episodes, the untrained "
                           << before;
}

// Eight updates of imitating CoScan on two small scenes (about half a minute
// here): on a scene it never saw, the policy explores as much as the
// untrained one in fewer steps, deterministic and sampled alike (on this
// machine: 231 -> 204 and 288 -> 241 steps, 100 % both).
TEST_F(TrainerTest, AShortImitationMakesAPolicyThatExploresAnUnseenSceneSoonerThanTheUntrainedOne) {
  auto o = options("short");
  o.config.training.scenes = "gibson-small:1,gibson-middle:1";
  o.config.training.max_steps = 200;
  o.config.training.updates = 8;
  o.config.training.epochs = 4;
  o.config.training.teacher = "coscan";
  auto t = Trainer::start(o);
  neural::Actor untrained{neural::ActorConfig{}};
  neural::save_actor(t->actor(), dir_ / "untrained.pt");
  neural::load_actor(untrained, dir_ / "untrained.pt");
  t->run();
  for (const bool sample : {false, true}) {
    SCOPED_TRACE(sample ? "sampled" : "deterministic");
    const episode::EpisodeResult before = evaluate(untrained, o.config, sample);
    const episode::EpisodeResult after = evaluate(t->actor(), o.config, sample);
    std::printf("%s: untrained %.1f %% in %d steps, trained %.1f %% in %d steps\n", sample ? "sampled" : "deterministic",
                before.coverage_pct, before.steps, after.coverage_pct, after.steps);
    EXPECT_GE(after.coverage_pct, before.coverage_pct - 0.5);
    EXPECT_LT(after.steps, before.steps);
  }
}

// The ablations of the paper's Table 4 train as the method does: the run's
// model file names the ablated architecture, its weights moved, and the
// planner "neural" given that file plans an episode with it.
TEST_F(TrainerTest, AnAblatedActorTrainsAndItsModelFilePlansAsTheNeuralPlanner) {
  for (const auto& [affinity, history] : {std::pair{"geodesic", true}, {"node-correlation", true}, {"learned", false}}) {
    SCOPED_TRACE(std::string(affinity) + (history ? "" : ", no history"));
    auto o = options(std::string("ablation-") + affinity + (history ? "" : "-no-history"));
    o.config.training.actor_affinity = affinity;
    o.config.training.actor_history = history;
    o.config.training.updates = 1;
    auto t = Trainer::start(o);
    const neural::ActorConfig expected{.use_history = history,
                                       .affinity = neural::affinity_from(affinity, "test")};
    EXPECT_EQ(t->actor()->config().architecture(), expected.architecture());
    const float bin_before = t->actor()->named_parameters()["bin_score"].item<float>();
    t->run();
    EXPECT_NE(t->actor()->named_parameters()["bin_score"].item<float>(), bin_before) << "the dustbin score learned nothing";
    const fs::path model = o.run_dir / "model.pt";
    EXPECT_EQ(neural::read_model_header(model).architecture, expected.architecture());

    Config c = o.config;
    c.planning.neural_model = model.string();
    episode::EpisodeOptions eo;
    eo.config = c;
    eo.planner = std::make_shared<neural::NeuralPlanner>(neural::NeuralPlannerOptions::from(c));  // reads the file
    eo.max_steps = 120;
    episode::Episode e(sim::resolve_scene("gibson-small:2", c).build(), eo);
    const episode::EpisodeResult r = e.run();
    EXPECT_GT(r.coverage_curve.back(), r.coverage_curve.front());
    std::size_t goals = 0;
    for (const auto& robot : r.robot_records) goals += robot.goals.size();
    EXPECT_GE(goals, r.robot_records.size()) << "the ablated planner gave the robots no goals";
  }
}

TEST_F(TrainerTest, AResumedRunCutsItsLogBackToTheCheckpoint) {
  auto o = options("cut");
  o.config.training.checkpoint_every = 100;  // only the last update checkpoints
  {
    auto t = Trainer::start(o);
    t->update();
    t->save_checkpoint();
    t->update();  // logged, never checkpointed: a crash here loses it
  }
  auto t = Trainer::resume(o);
  EXPECT_EQ(plot::read_learning_log((dir_ / "cut" / "log.csv").string()).rows.size(), 1u);
  t->update();
  const auto log = plot::read_learning_log((dir_ / "cut" / "log.csv").string());
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_EQ(log.rows[1].update, 2);
}

TEST_F(TrainerTest, AResumedRunFromAnOlderLogGetsTheNewColumnsEmpty) {
  auto o = options("older");
  {
    auto t = Trainer::start(o);
    t->update();
    t->save_checkpoint();
  }
  // The log as a comap without the gradient_cosine column wrote it.
  const auto csv = dir_ / "older" / "log.csv";
  std::string header, row;
  {
    std::ifstream in(csv);
    std::getline(in, header), std::getline(in, row);
  }
  const auto drop_last = [](std::string line) { return line.erase(line.rfind(',')); };
  ASSERT_EQ(drop_last(header).find("gradient_cosine"), std::string::npos);
  std::ofstream(csv) << drop_last(header) << '\n' << drop_last(row) << '\n';
  auto t = Trainer::resume(o);
  t->update();
  std::ifstream in(csv);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], header);
  const auto commas = [](const std::string& l) { return std::count(l.begin(), l.end(), ','); };
  EXPECT_EQ(commas(lines[1]), commas(header)) << lines[1];
  EXPECT_EQ(lines[1].back(), ',') << "the older row gets the new column empty, at the end";
  EXPECT_EQ(commas(lines[2]), commas(header));
  EXPECT_EQ(plot::read_learning_log(csv.string()).rows.size(), 2u);
}

TEST_F(TrainerTest, AMissingOrTruncatedCheckpointIsNamed) {
  auto o = options("bad");
  try {
    (void)Trainer::resume(o);
    FAIL() << "no exception";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("checkpoint.pt"), std::string::npos) << e.what();
  }
  {
    auto t = Trainer::start(o);
    t->update();
    t->save_checkpoint();
  }
  const fs::path file = dir_ / "bad" / "checkpoint.pt";
  fs::resize_file(file, fs::file_size(file) / 2);
  try {
    (void)Trainer::resume(o);
    FAIL() << "no exception";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kParseError);
    EXPECT_NE(std::string(e.what()).find("checkpoint.pt"), std::string::npos) << e.what();
  }
  auto other = o;
  other.config.training.critic = "authors";
  {
    auto t = Trainer::start(options("light"));
    t->update();
    t->save_checkpoint();
  }
  other.run_dir = dir_ / "light";
  try {
    (void)Trainer::resume(other);
    FAIL() << "no exception";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("critic"), std::string::npos) << e.what();
  }
}

TEST(TrainingScenes, AListOfNamesOrAClearError) {
  TrainingConfig c;
  EXPECT_EQ(training_scenes(c).size(), 9u);
  c.scenes = "gibson-small:1,,gibson-large:2";
  EXPECT_THROW((void)training_scenes(c), Exception);
  c.scenes = "";
  EXPECT_THROW((void)training_scenes(c), Exception);
}

TEST(CriticChannels, ASmallMapIsPaddedAndALargeOneMaxPooled) {
  planning::Observation ob;
  for (const int side : {60, 200}) {
    ob.pooled = GridGeometry{side, side, 0.4, {0, 0}};
    for (GridMap<float>* g : {&ob.obstacle, &ob.frontier, &ob.robots, &ob.trajectory, &ob.explored, &ob.explorable})
      *g = GridMap<float>(ob.pooled, 0.0f);
    ob.frontier(side - 1, 0) = 1.0f;
    const torch::Tensor t = critic_channels(ob);
    ASSERT_EQ(t.sizes(), (std::vector<int64_t>{6, 120, 120}));
    EXPECT_EQ(t.sum().item<float>(), 1.0f) << side;
    EXPECT_EQ(t[1].sum().item<float>(), 1.0f) << side;
    const int64_t col = side <= 120 ? side - 1 : 119;
    EXPECT_EQ(t[1][0][col].item<float>(), 1.0f) << side;
  }
}

}  // namespace
}  // namespace comap::training

