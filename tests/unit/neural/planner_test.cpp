// The planner "neural" on a partly explored map of a generated scene: the
// graph it builds from the observation, its goals from a saved model, one
// batched plan for many inputs, seeded sampling, an episode driven by it,
// and a clear error for a model file it cannot use.
#include "comap/neural/planner.hpp"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "../planning/planning_fixture.hpp"
#include "../../file_contents.hpp"
#include "comap/core/result.hpp"
#include "comap/episode/episode.hpp"
#include "comap/neural/model_file.hpp"

namespace comap::neural {
namespace {

namespace fs = std::filesystem;

class NeuralPlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    torch::set_num_threads(1);
    dir_ = fs::temp_directory_path() / ("comap_neural_planner_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    torch::manual_seed(5);
    Actor actor;
    model_ = dir_ / "actor.pt";
    save_actor(actor, model_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static planning::PlanningInput input(std::uint64_t spawn_seed, int robots = 3) {
    const auto f = planning::testing::make_fixture("gibson-middle", 1, robots, 6.0, spawn_seed);
    auto in = planning::prepare_planning_input(f.map, f.robots);
    in.seed = spawn_seed;
    return in;
  }
  NeuralPlannerOptions options(bool sample = false) const {
    NeuralPlannerOptions o;
    o.model = model_;
    o.sample = sample;
    return o;
  }

  fs::path dir_, model_;
};

TEST_F(NeuralPlannerTest, TheGraphKeepsTheObservationsNodesOrderAndDistances) {
  const auto in = input(1);
  const auto ob = planning::make_observation(in);
  const Graph g = graph_of(ob);
  validate(g);
  ASSERT_EQ(g.robot_count(), 3);
  ASSERT_EQ(static_cast<std::size_t>(g.frontier_count()), ob.frontier_count());
  for (int r = 0; r < 3; ++r) {
    EXPECT_EQ(g.robots[r].row, ob.robot_nodes[r].cell.y);
    EXPECT_EQ(g.robots[r].col, ob.robot_nodes[r].cell.x);
    const auto nf = node_input(g.robots[r], NodeKind::kRobot);
    for (int i = 0; i < 4; ++i) EXPECT_FLOAT_EQ(nf.values[i], ob.robot_nodes[r].features[i]);
  }
  for (int f = 0; f < g.frontier_count(); ++f) {
    EXPECT_EQ(g.frontiers[f].row, ob.frontier_nodes[f].cell.y);
    const auto nf = node_input(g.frontiers[f], NodeKind::kFrontier);
    for (int i = 0; i < 4; ++i) EXPECT_FLOAT_EQ(nf.values[i], ob.frontier_nodes[f].features[i]);
  }
  EXPECT_EQ(g.distance, ob.distances);
  EXPECT_EQ(g.outside_window, ob.outside_window);
  EXPECT_EQ(g.history_robots.size(), ob.history_robot_nodes.size());
  EXPECT_EQ(g.history_goals.size(), ob.history_goal_nodes.size());
}

TEST_F(NeuralPlannerTest, FieldsMarchedToItsHorizonGiveTheSameObservationAndPlan) {
  const auto& f = planning::testing::half_explored(3);
  const planning::PlanningInput whole = planning::prepare_planning_input(f.map, f.robots);
  const NeuralPlanner planner(options());
  planning::PrepareOptions prep;
  prep.field_horizon_m = planner.field_horizon_m();
  EXPECT_NEAR(prep.field_horizon_m, 20.02f, 1e-3f);  // 4 units of 5 m, times eq. 7's largest divisor
  const planning::PlanningInput near = planning::prepare_planning_input(f.map, f.robots, prep);
  std::size_t cut = 0;
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t i = 0; i < whole.robot_fields[r].data().size(); ++i)
      cut += std::isfinite(whole.robot_fields[r].data()[i]) && !std::isfinite(near.robot_fields[r].data()[i]);
  EXPECT_GT(cut, 10000u);  // or this test would show nothing
  const auto a = planning::make_observation(whole), b = planning::make_observation(near);
  EXPECT_EQ(a.distances, b.distances);
  EXPECT_EQ(a.unreachable, b.unreachable);
  ASSERT_EQ(a.distance_fields.size(), b.distance_fields.size());
  for (std::size_t r = 0; r < a.distance_fields.size(); ++r) EXPECT_EQ(a.distance_fields[r].data(), b.distance_fields[r].data());
  const auto pa = planner.plan(whole), pb = planner.plan(near);
  EXPECT_EQ(pa.nodes, pb.nodes);
  EXPECT_EQ(pa.goals, pb.goals);
}

TEST_F(NeuralPlannerTest, ANewPolicyIsUsedFromTheNextPlanAndBadOneChangesNothing) {
  NeuralPlanner planner(options());
  EXPECT_EQ(planner.policy_version(), 0u);
  torch::manual_seed(9);
  const fs::path other_file = dir_ / "other.pt";
  save_actor(Actor{}, other_file);
  NeuralPlannerOptions other_options = options();
  other_options.model = other_file;
  const NeuralPlanner other(other_options);
  const auto in = input(1);
  const auto before = planner.plan(in);
  ASSERT_NE(before.nodes, other.plan(in).nodes) << "pick another seed: both models plan alike here";

  const std::vector<std::uint8_t> bytes = testing::read_bytes(other_file);
  planner.use_policy(bytes, 7, "train/policy version 7");
  EXPECT_EQ(planner.policy_version(), 7u);
  EXPECT_EQ(planner.plan(in).nodes, other.plan(in).nodes);

  EXPECT_THROW(planner.use_policy(std::vector<std::uint8_t>(100, 1), 8, "train/policy version 8"), Exception);
  EXPECT_EQ(planner.policy_version(), 7u);
  EXPECT_EQ(planner.plan(in).nodes, other.plan(in).nodes);
}

TEST_F(NeuralPlannerTest, EveryRobotGetsAGoalFromASavedModel) {
  const NeuralPlanner planner(options());
  const auto in = input(1);
  const auto a = planner.plan(in);
  ASSERT_EQ(a.goals.size(), 3u);
  for (std::size_t r = 0; r < 3; ++r) {
    ASSERT_TRUE(a.goals[r]) << "robot " << r << ": " << a.reasons[r];
    EXPECT_TRUE(in.map.geometry().contains(in.map.geometry().world_to_cell(*a.goals[r])));
    if (a.nodes[r] >= 0) {
      EXPECT_EQ(*a.goals[r], in.frontiers.nodes[static_cast<std::size_t>(a.nodes[r])].position);
    }
  }
}

TEST_F(NeuralPlannerTest, TheDeterministicModeSendsRobotsToFrontierNodesOnly) {
  // Robot cells are candidates of the network, but a deterministic robot sent
  // to one (its own: it stays; a teammate's: they meet and stand) is stuck for
  // good. Without the rule, 11 of these 18 robots get one (random weights, seed 5).
  int robot_cell_goals = 0;
  for (const std::uint64_t seed : {1, 2, 3, 4, 5, 6}) {
    const NeuralPlanner planner(options());
    const auto in = input(seed);
    const auto ob = planning::make_observation(in);
    const auto a = planner.plan(in);
    for (std::size_t r = 0; r < in.robots.size(); ++r) {
      ASSERT_TRUE(a.goals[r]) << "spawn seed " << seed << ", robot " << r << ": " << a.reasons[r];
      const Point2 own = ob.goal_of(in.static_map.geometry(), ob.robot_nodes[r].cell);
      EXPECT_GT((*a.goals[r] - own).norm(), 1e-9) << "spawn seed " << seed << ", robot " << r << " told to stay";
      if (a.nodes[r] < 0) ++robot_cell_goals;
    }
  }
  EXPECT_EQ(robot_cell_goals, 0);
}

TEST_F(NeuralPlannerTest, OneBatchedPlanForManyInputsEqualsAPlanForEach) {
  for (const bool sample : {false, true}) {
    const NeuralPlanner planner(options(sample));
    const auto a = input(1), b = input(2, 2), c = input(3);
    const auto all = planner.plan_all({&a, &b, &c});
    ASSERT_EQ(all.size(), 3u);
    const planning::PlanningInput* each[] = {&a, &b, &c};
    for (std::size_t i = 0; i < 3; ++i) {
      const auto one = planner.plan(*each[i]);
      EXPECT_EQ(one.nodes, all[i].nodes) << "input " << i << (sample ? " sampled" : "");
      EXPECT_EQ(one.goals, all[i].goals) << "input " << i << (sample ? " sampled" : "");
    }
  }
}

TEST_F(NeuralPlannerTest, SamplingDependsOnlyOnTheSeedAndTheCycle) {
  const NeuralPlanner planner(options(true));
  auto in = input(1);
  const auto first = planner.plan(in);
  EXPECT_EQ(planner.plan(in).goals, first.goals);
  bool differs = false;
  for (int cycle = 1; cycle < 20 && !differs; ++cycle) {
    in.cycle = cycle;
    differs = planner.plan(in).goals != first.goals;
  }
  EXPECT_TRUE(differs) << "20 cycles drew the same goals: the draws do not follow the cycle";
}

TEST_F(NeuralPlannerTest, NoFrontierGivesNoGoalsWithAReason) {
  const NeuralPlanner planner(options());
  auto in = input(1);
  in.frontiers.nodes.clear();
  const auto a = planner.plan(in);
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_FALSE(a.goals[r]);
    EXPECT_EQ(a.reasons[r], "no frontier");
  }
}

TEST_F(NeuralPlannerTest, TheRegistryBuildsItFromTheConfigsModelAndNamesAMissingOne) {
  register_neural_planner();
  register_neural_planner();  // a second call is harmless
  EXPECT_TRUE(planning::global_planner_traits("neural").needs_weights);
  Config c;
  c.planning.neural_model = model_.string();
  EXPECT_EQ(planning::make_global_planner("neural", c)->name(), "neural");
  c.planning.neural_model = (dir_ / "nowhere.pt").string();
  try {
    (void)planning::make_global_planner("neural", c);
    FAIL() << "no exception for a missing model file";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("nowhere.pt"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "junk.pt") << "not a model";
  c.planning.neural_model = (dir_ / "junk.pt").string();
  EXPECT_THROW((void)planning::make_global_planner("neural", c), Exception);
}

TEST_F(NeuralPlannerTest, AnEpisodeRunsWithIt) {
  episode::EpisodeOptions o;
  o.planner = std::make_shared<NeuralPlanner>(options());
  o.max_steps = 120;
  o.config.sim.threads = 1;
  episode::Episode e(sim::generate_scene("gibson-small", 1), o);
  const auto result = e.run();
  EXPECT_EQ(result.planner, "neural");
  EXPECT_GT(result.global_plans, 0);
  EXPECT_GT(result.coverage_pct, result.coverage_curve.front());
  EXPECT_LE(result.steps, 120);
}

}  // namespace
}  // namespace comap::neural
