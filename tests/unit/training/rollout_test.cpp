// The collecting half of training: a round split among rollout workers gives
// the traces one worker gives alone, and the learner the same update from
// them; an episode's trace survives its experience payload bit for bit, and a
// bad payload is refused with what is wrong; with a teacher, the teacher acts
// and labels.
#include "comap/training/rollout.hpp"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>

#include "comap/core/result.hpp"
#include "comap/episode/episode.hpp"
#include "comap/neural/policy.hpp"
#include "comap/sim/scene_source.hpp"
#include "comap/training/experience.hpp"
#include "comap/training/trainer.hpp"

namespace comap::training {
namespace {

namespace fs = std::filesystem;

/// Three short episodes a round on two small scenes, one thread for libtorch.
Config tiny() {
  Config c;
  c.seed = 5;
  c.training.scenes = "gibson-small:1,gibson-small:2";
  c.training.environments = 3;
  c.training.max_steps = 50;
  c.training.epochs = 1;
  c.training.minibatches = 2;
  c.training.torch_threads = 1;
  return c;
}

void expect_same_graph(const neural::Graph& a, const neural::Graph& b) {
  auto cells = [](const std::vector<neural::Cell>& v) {
    std::vector<int> out;
    for (const auto& c : v) out.push_back(c.row), out.push_back(c.col);
    return out;
  };
  EXPECT_EQ(cells(a.robots), cells(b.robots));
  EXPECT_EQ(cells(a.frontiers), cells(b.frontiers));
  EXPECT_EQ(cells(a.history_robots), cells(b.history_robots));
  EXPECT_EQ(cells(a.history_goals), cells(b.history_goals));
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.outside_window, b.outside_window);
}

void expect_same_trace(const Trace& a, const Trace& b) {
  EXPECT_EQ(a.slot, b.slot);
  EXPECT_EQ(a.terminated, b.terminated);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.coverage_pct, b.coverage_pct);
  EXPECT_EQ(a.rewards, b.rewards);
  EXPECT_EQ(a.periods, b.periods);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    SCOPED_TRACE("sample " + std::to_string(k));
    expect_same_graph(a.samples[k].graph, b.samples[k].graph);
    EXPECT_EQ(a.samples[k].actions, b.samples[k].actions);
    EXPECT_EQ(a.samples[k].teacher_actions, b.samples[k].teacher_actions);
    EXPECT_EQ(a.samples[k].log_prob, b.samples[k].log_prob);
    EXPECT_TRUE(torch::equal(a.samples[k].channels, b.samples[k].channels));
  }
  ASSERT_EQ(a.bootstrap_channels.defined(), b.bootstrap_channels.defined());
  if (a.bootstrap_channels.defined()) {
    EXPECT_TRUE(torch::equal(a.bootstrap_channels, b.bootstrap_channels));
  }
}

TEST(RoundTasks, SlotsScenesAndSeedsFollowTheUpdate) {
  const Config c = tiny();
  const auto a = round_tasks(c, 4), again = round_tasks(c, 4), next = round_tasks(c, 5);
  ASSERT_EQ(a.size(), 3U);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a[k].slot, k);
    EXPECT_EQ(a[k].scene, again[k].scene);
    EXPECT_EQ(a[k].seed, again[k].seed);
    EXPECT_EQ(a[k].action_seed, again[k].action_seed);
    EXPECT_NE(a[k].seed, next[k].seed);
  }
  EXPECT_EQ(a[0].scene, "gibson-small:1");  // (4 x 3 + 0) mod 2
  EXPECT_EQ(a[1].scene, "gibson-small:2");
  EXPECT_NE(a[0].action_seed, a[1].action_seed);
}

class SplitRound : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("comap_rollout_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SplitRound, TwoWorkersGiveOneWorkersTracesAndTheSameUpdate) {
  TrainerOptions o;
  o.config = tiny();
  o.run_dir = dir_ / "whole";
  auto whole = Trainer::start(o);
  o.run_dir = dir_ / "split";
  auto split = Trainer::start(o);

  const auto tasks = round_tasks(o.config, 1);
  RolloutWorker one(o.config), a(o.config), b(o.config);
  const Rollout alone = one.collect(whole->actor(), tasks);
  // Worker a takes slots 0 and 2, worker b slot 1; b's traces come in first.
  Rollout parts = b.collect(split->actor(), {tasks[1]});
  Rollout other = a.collect(split->actor(), {tasks[0], tasks[2]});
  for (auto& t : other.traces) parts.traces.push_back(std::move(t));

  std::vector<const Trace*> by_slot(3);
  for (const auto& t : parts.traces) by_slot[static_cast<std::size_t>(t.slot)] = &t;
  bool some_samples = false;
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE("slot " + std::to_string(k));
    expect_same_trace(alone.traces[k], *by_slot[k]);
    some_samples |= !alone.traces[k].samples.empty();
  }
  ASSERT_TRUE(some_samples);

  whole->update();  // collects the same round in process
  split->update_with(std::move(parts), 0.0);
  const auto pa = whole->actor()->named_parameters(), pb = split->actor()->named_parameters();
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  const auto ca = whole->critic()->named_parameters(), cb = split->critic()->named_parameters();
  for (const auto& p : ca) EXPECT_TRUE(torch::equal(p.value(), cb[p.key()])) << p.key();
  EXPECT_EQ(whole->log().back().decisions, split->log().back().decisions);
  EXPECT_EQ(whole->log().back().policy_loss, split->log().back().policy_loss);
}

TEST(Imitation, WithTheWholeShareTheTeachersOwnEpisodeIsRunAndEveryDecisionLabelled) {
  Config c = tiny();
  c.training.max_steps = 120;
  c.training.teacher = "coscan";
  RolloutWorker worker(c);
  torch::manual_seed(1);
  neural::Actor actor{neural::ActorConfig{}};
  const EpisodeTask task = round_tasks(c, 1).front();
  const Trace t = worker.collect(actor, {task}).traces.front();
  ASSERT_GE(t.samples.size(), 2U);
  int labelled = 0;
  for (const Sample& s : t.samples) {
    ASSERT_EQ(s.teacher_actions.size(), s.actions.size());
    for (std::size_t r = 0; r < s.actions.size(); ++r) {
      if (s.teacher_actions[r] < 0) continue;
      ++labelled;
      EXPECT_EQ(s.actions[r], s.teacher_actions[r]) << "the action recorded is the teacher's";
    }
  }
  EXPECT_GT(labelled, static_cast<int>(t.samples.size()));

  // The teacher planned every decision: the episode is CoScan's own.
  episode::EpisodeOptions eo;
  eo.config = c;
  eo.config.seed = task.seed;
  eo.global_planner = "coscan";
  eo.max_steps = c.training.max_steps;
  episode::Episode e(sim::resolve_scene(task.scene, c).build(), eo);
  const episode::EpisodeResult coscan = e.run();
  EXPECT_EQ(t.steps, coscan.steps);
  EXPECT_EQ(t.coverage_pct, coscan.coverage_pct);
  EXPECT_EQ(t.reward, coscan.reward);

  expect_same_trace(t, decode_trace(encode_trace(t), "payload"));  // the labels travel too
}

TEST(Imitation, AnUnknownTeacherIsNamed) {
  Config c = tiny();
  c.training.teacher = "cosacn";
  try {
    RolloutWorker worker(c);
    FAIL() << "no error";
  } catch (const Exception& e) {
    EXPECT_NE(std::string(e.what()).find("cosacn"), std::string::npos) << e.what();
  }
}

/// Whether node f of g lies on a robot's cell, and whether g has a node that does not.
bool on_a_robot(const neural::Graph& g, int f) {
  for (const auto& r : g.robots)
    if (r.row == g.frontiers[f].row && r.col == g.frontiers[f].col) return true;
  return false;
}
bool has_other_nodes(const neural::Graph& g) {
  for (int f = 0; f < g.frontier_count(); ++f)
    if (!on_a_robot(g, f)) return true;
  return false;
}

TEST(ActionSpace, WithoutRobotCellsNoSampleIsOneAndItsLogProbIsTheOneTheUpdateScores) {
  // The geodesic ablation's affinity is highest at a robot's own cell
  // (distance 0), so with robot cells in the action space most draws stay.
  auto draws_on_robot_cells = [](bool robot_cells) {
    Config c = tiny();
    c.training.max_steps = 120;
    c.planning.neural_sample_robot_cells = robot_cells;
    RolloutWorker worker(c);
    torch::manual_seed(1);
    neural::Actor actor{neural::ActorConfig{.affinity = neural::Affinity::kGeodesic}};
    const Trace t = worker.collect(actor, {round_tasks(c, 1).front()}).traces.front();
    EXPECT_GE(t.samples.size(), 2U);
    int on_robot_cells = 0;
    for (const Sample& s : t.samples) {
      for (const int f : s.actions) on_robot_cells += on_a_robot(s.graph, f) && has_other_nodes(s.graph);
      const neural::GraphBatch batch = neural::make_batch({s.graph});
      torch::NoGradGuard no_grad;
      const std::vector<int64_t> actions(s.actions.begin(), s.actions.end());
      const auto scored = neural::log_prob(policy_logits(actor->forward(batch).logits, batch, c),
                                           torch::tensor(actions).view({1, -1}), batch.robot_mask);
      EXPECT_NEAR(scored[0].item<double>(), s.log_prob, 1e-4);
    }
    return on_robot_cells;
  };
  EXPECT_GT(draws_on_robot_cells(true), 0);
  EXPECT_EQ(draws_on_robot_cells(false), 0);
}

TEST(ActionSpace, ATeacherWithoutRobotCellsIsRefusedNamingBothKeys) {
  Config c = tiny();
  c.training.teacher = "coscan";
  c.planning.neural_sample_robot_cells = false;
  const fs::path dir = fs::temp_directory_path() / ("comap-action-space-" + std::to_string(::getpid()));
  try {
    (void)start_training(TrainerOptions{.config = c, .run_dir = dir});
    FAIL() << "no error";
  } catch (const Exception& e) {
    EXPECT_NE(std::string(e.what()).find("neural_sample_robot_cells"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("training.teacher"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------

/// One real episode's trace, cut by a short horizon (so it has bootstrap channels).
const Trace& collected() {
  static const Trace trace = [] {
    Config c = tiny();
    c.training.max_steps = 40;
    RolloutWorker w(c);
    torch::manual_seed(1);
    neural::Actor actor{neural::ActorConfig{}};
    auto tasks = round_tasks(c, 1);
    tasks.resize(1);
    return w.collect(actor, tasks).traces.front();
  }();
  return trace;
}

std::string error_of(const std::vector<std::uint8_t>& payload) {
  try {
    decode_trace(payload, "train/experience from w1, round 3, slot 0");
  } catch (const Exception& e) {
    return e.what();
  }
  return "";
}

TEST(Experience, AnEpisodeSurvivesItsPayloadBitForBit) {
  const Trace& t = collected();
  ASSERT_FALSE(t.samples.empty());
  ASSERT_TRUE(t.bootstrap_channels.defined());
  // Each action lasted at most a planning period (a plan is due every 25
  // steps, sooner for a robot that is idle) and at least a step.
  ASSERT_EQ(t.periods.size(), t.rewards.size());
  for (const float p : t.periods) EXPECT_TRUE(p >= 1.0f / 25 && p <= 1.0f) << p;
  const auto payload = encode_trace(t);
  // Deflated: a sample's critic input alone is 86,400 bytes raw.
  EXPECT_LT(payload.size(), t.samples.size() * 86400 / 4);
  expect_same_trace(t, decode_trace(payload, "payload"));
}

TEST(Experience, ABadPayloadIsRefusedSayingWhatIsWrong) {
  const auto good = encode_trace(collected());
  EXPECT_NE(error_of({1, 2, 3}).find("no 'CMXP' header"), std::string::npos);

  auto other_version = good;
  other_version[4] = 9;
  EXPECT_NE(error_of(other_version).find("format version 9, expected 3"), std::string::npos);

  auto truncated = good;
  truncated.resize(good.size() / 2);
  EXPECT_NE(error_of(truncated).find("truncated or corrupt"), std::string::npos);

  auto huge = good;
  huge[15] = 0x7f;  // the raw size's top byte
  EXPECT_NE(error_of(huge).find("above the bound"), std::string::npos);

  Trace bad_action = collected();
  bad_action.samples[0].actions[0] = bad_action.samples[0].graph.frontier_count();
  EXPECT_NE(error_of(encode_trace(bad_action)).find("sample 0: an action outside its robot's row"), std::string::npos);

  Trace bad_channel = collected();
  bad_channel.samples[0].channels = bad_channel.samples[0].channels.clone();
  bad_channel.samples[0].channels[0][0][0] = 2;
  EXPECT_NE(error_of(encode_trace(bad_channel)).find("other than 0 and 1"), std::string::npos);

  Trace bad_period = collected();
  bad_period.periods.at(0) = -1.0f;
  EXPECT_NE(error_of(encode_trace(bad_period)).find("a negative period"), std::string::npos);
  bad_period.periods.pop_back();
  EXPECT_NE(error_of(encode_trace(bad_period)).find("not one period per reward"), std::string::npos);

  Trace bad_reward = collected();
  bad_reward.rewards.at(0) = std::nanf("");
  EXPECT_NE(error_of(encode_trace(bad_reward)).find("non-finite reward"), std::string::npos);

  Trace bad_graph = collected();
  bad_graph.samples[0].graph.distance.pop_back();
  const std::string e = error_of(encode_trace(bad_graph));
  EXPECT_NE(e.find("train/experience from w1, round 3, slot 0"), std::string::npos) << e;
  EXPECT_NE(e.find("sample 0"), std::string::npos) << e;
}

}  // namespace
}  // namespace comap::training
