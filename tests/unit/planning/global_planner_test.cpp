// One conformance suite, run over every registered global planner.
#include "comap/planning/global_planner.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <thread>

#include "comap/core/result.hpp"
#include "comap/planning/fmm.hpp"
#include "planning_fixture.hpp"

namespace comap::planning {
namespace {

struct Case {
  std::string planner;
  int robots;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.planner << " with " << c.robots << " robots"; }

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return info.param.planner + "_" + std::to_string(info.param.robots) + "_robots";
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (const auto& name : global_planner_names())
    for (int robots : {1, 3, 8, 64}) cases.push_back({name, robots});
  return cases;
}

/// Inputs shared across cases: building them (spawning, fields) costs more than planning.
const PlanningInput& input_for(int robots) {
  static std::map<int, PlanningInput> cache;
  auto it = cache.find(robots);
  if (it == cache.end()) {
    const auto f = testing::make_fixture(robots > 8 ? "mp3d-large" : "gibson-large", 2, robots, robots > 8 ? 9.0 : 5.0);
    it = cache.emplace(robots, prepare_planning_input(f.map, f.robots)).first;
  }
  return it->second;
}

class Conformance : public ::testing::TestWithParam<Case> {};

TEST_P(Conformance, EveryRobotGetsAReachableFrontier) {
  const PlanningInput& in = input_for(GetParam().robots);
  ASSERT_EQ(in.robots.size(), static_cast<std::size_t>(GetParam().robots));
  ASSERT_GT(in.frontiers.nodes.size(), 0u);
  const auto a = make_global_planner(GetParam().planner)->plan(in);
  ASSERT_EQ(a.goals.size(), in.robots.size());
  ASSERT_EQ(a.nodes.size(), in.robots.size());
  for (std::size_t r = 0; r < in.robots.size(); ++r) {
    bool reachable = false;
    for (std::size_t n = 0; n < in.frontiers.nodes.size(); ++n) reachable |= std::isfinite(in.distance(r, n));
    if (!reachable) {
      EXPECT_FALSE(a.goals[r].has_value());
      EXPECT_EQ(a.reasons[r], "no reachable frontier");
      continue;
    }
    ASSERT_TRUE(a.goals[r].has_value()) << "robot " << r << ": " << a.reasons[r];
    ASSERT_GE(a.nodes[r], 0);
    EXPECT_TRUE(std::isfinite(in.distance(r, a.nodes[r]))) << "robot " << r << " sent to an unreachable node";
    EXPECT_EQ(*a.goals[r], in.frontiers.nodes[a.nodes[r]].position);
  }
}

TEST_P(Conformance, NoTwoRobotsShareAGoalWhenThereAreEnoughFrontiers) {
  const auto planner = make_global_planner(GetParam().planner);
  if (!global_planner_traits(GetParam().planner).coordinates) GTEST_SKIP() << GetParam().planner << " does not coordinate (by definition)";
  const PlanningInput& in = input_for(GetParam().robots);
  if (in.frontiers.nodes.size() < in.robots.size()) GTEST_SKIP() << "fewer frontier nodes than robots";
  const auto a = planner->plan(in);
  std::set<int> used;
  for (int n : a.nodes)
    if (n >= 0) {
      EXPECT_TRUE(used.insert(n).second) << "node " << n << " given twice";
    }
}

TEST_P(Conformance, DeterministicBySeed) {
  PlanningInput in = input_for(GetParam().robots);
  in.seed = 7;
  const auto a = make_global_planner(GetParam().planner)->plan(in);
  const auto b = make_global_planner(GetParam().planner)->plan(in);
  EXPECT_EQ(a.nodes, b.nodes);
}

TEST_P(Conformance, OneInstanceOnFourThreadsPlansAsFourInstancesDo) {
  // A policy shared by many environments: the planner keeps nothing between
  // plans, so who calls it when changes nothing.
  const PlanningInput& base = input_for(GetParam().robots);
  std::vector<PlanningInput> inputs(4, base);
  for (std::size_t i = 0; i < inputs.size(); ++i) inputs[i].seed = 100 + i, inputs[i].cycle = static_cast<int>(i);
  std::vector<Assignment> alone;
  for (const auto& in : inputs) alone.push_back(make_global_planner(GetParam().planner)->plan(in));
  const std::shared_ptr<const GlobalPlanner> shared = make_global_planner(GetParam().planner);
  std::vector<Assignment> together(inputs.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < inputs.size(); ++i)
    threads.emplace_back([&, i] { together[i] = shared->plan(inputs[i]); });
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < inputs.size(); ++i) EXPECT_EQ(together[i].nodes, alone[i].nodes) << "input " << i;
  std::vector<const PlanningInput*> batch;
  for (const auto& in : inputs) batch.push_back(&in);
  const auto all = shared->plan_all(batch);
  ASSERT_EQ(all.size(), inputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) EXPECT_EQ(all[i].nodes, alone[i].nodes) << "input " << i;
}

TEST_P(Conformance, ZeroFrontiersGiveNoGoalsWithAReason) {
  const PlanningInput& full = input_for(GetParam().robots);
  PlanningInput in = full;
  in.frontiers = mapping::Frontiers{};
  const auto a = make_global_planner(GetParam().planner)->plan(in);
  ASSERT_EQ(a.goals.size(), in.robots.size());
  for (std::size_t r = 0; r < in.robots.size(); ++r) {
    EXPECT_FALSE(a.goals[r].has_value());
    EXPECT_EQ(a.reasons[r], "no frontier");
  }
  EXPECT_FALSE(in.any_frontier_reachable());
}

INSTANTIATE_TEST_SUITE_P(Registry, Conformance, ::testing::ValuesIn(all_cases()), case_name);

TEST(GlobalPlannerRegistry, UnknownNameListsTheValidOnes) {
  EXPECT_THAT([] { make_global_planner("oracle"); },
              ::testing::ThrowsMessage<Exception>(::testing::HasSubstr("valid: nearest, greedy, vorseg, mtsp, coscan")));
}

/// A planner of the test's own: every robot to the frontier node the config's
/// planning.global_period_steps names (mod the count), to see the config reach it.
class NodeByConfig final : public GlobalPlanner {
 public:
  explicit NodeByConfig(int node) : node_(node) {}
  std::string name() const override { return "node-by-config"; }
  Assignment plan(const PlanningInput& in) const override {
    Assignment a;
    const int n = static_cast<int>(in.frontiers.nodes.size());
    for (std::size_t r = 0; r < in.robots.size(); ++r) {
      a.nodes.push_back(n ? node_ % n : -1);
      a.goals.push_back(n ? std::optional<Point2>(in.frontiers.nodes[node_ % n].position) : std::nullopt);
      a.reasons.push_back(n ? "" : "no frontier");
    }
    return a;
  }

 private:
  int node_;
};

TEST(GlobalPlannerRegistry, APlannerRegisteredWithItsTraitsIsBuiltFromTheConfig) {
  register_global_planner("node-by-config", {false, true, false},
                          [](const Config& c) { return std::make_unique<NodeByConfig>(c.planning.global_period_steps); });
  const auto names = global_planner_names();
  EXPECT_EQ(names.back(), "node-by-config");
  EXPECT_TRUE(global_planner_traits("node-by-config").needs_weights);
  EXPECT_FALSE(global_planner_traits("node-by-config").coordinates);
  EXPECT_FALSE(global_planner_traits("coscan").needs_weights);
  Config c;
  c.planning.global_period_steps = 3;
  const auto a = make_global_planner("node-by-config", c)->plan(input_for(3));
  EXPECT_EQ(a.nodes, (std::vector<int>{3, 3, 3}));
  EXPECT_THAT([] { register_global_planner("coscan", {}, [](const Config&) { return make_global_planner("greedy"); }); },
              ::testing::ThrowsMessage<Exception>(::testing::HasSubstr("'coscan' is registered already")));
  EXPECT_THAT([] { global_planner_traits("oracle"); },
              ::testing::ThrowsMessage<Exception>(::testing::HasSubstr("unknown global planner 'oracle'")));
}

TEST(PlanningInput, FieldsStartAtTheRobotsAndFrontiersAreReachable) {
  const PlanningInput& in = input_for(3);
  ASSERT_EQ(in.robot_fields.size(), 3u);
  const auto& g = in.map.geometry();
  for (std::size_t r = 0; r < 3; ++r) EXPECT_EQ(in.robot_fields[r][g.world_to_cell(in.robots[r].pose.translation())], 0.0f);
  EXPECT_TRUE(in.any_frontier_reachable());
  // The robots' own cells are open in the static map, occupied in the fused one.
  const Cell under = g.world_to_cell(in.robots[1].pose.translation());
  EXPECT_TRUE(in.map.is_occupied(under));
  EXPECT_TRUE(in.static_map.is_free(under));
}

TEST(PlanningInput, FieldsMarchedToAHorizonHoldTheWholeFieldsValuesUpToIt) {
  const auto& f = testing::half_explored(3);
  const PlanningInput whole = prepare_planning_input(f.map, f.robots);
  PrepareOptions limited;
  limited.field_horizon_m = 20.0f;
  const PlanningInput near = prepare_planning_input(f.map, f.robots, limited);
  ASSERT_EQ(near.robot_fields.size(), 3u);
  std::size_t cut = 0, kept_whole = 0;
  for (std::size_t r = 0; r < 3; ++r) {
    const auto& a = whole.robot_fields[r].data();
    const auto& b = near.robot_fields[r].data();
    ASSERT_EQ(a.size(), b.size());
    float nearest = kUnreachable;  // the robot's nearest frontier node
    for (const auto& n : whole.frontiers.nodes) nearest = std::min(nearest, whole.robot_fields[r][n.cell]);
    if (nearest > 20.01f) {  // none within the horizon: the whole field
      EXPECT_EQ(b, a) << "robot " << r;
      ++kept_whole;
      continue;
    }
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (a[i] <= 20.0f) ASSERT_EQ(b[i], a[i]) << "robot " << r << ", cell " << i;  // bit for bit
      else if (a[i] > 20.01f) ASSERT_FALSE(std::isfinite(b[i])) << "robot " << r << ", cell " << i;
      cut += std::isfinite(a[i]) && !std::isfinite(b[i]);
    }
  }
  EXPECT_GT(cut, 10000u);  // the horizon saves work on this map
  EXPECT_LT(kept_whole, 3u);
  EXPECT_TRUE(near.any_frontier_reachable());
}

TEST(PlanningInput, ARobotWithNoFrontierWithinTheHorizonGetsItsWholeField) {
  const auto& f = testing::half_explored(3);
  const PlanningInput whole = prepare_planning_input(f.map, f.robots);
  PrepareOptions limited;
  limited.field_horizon_m = 0.05f;  // half a cell: no frontier node is that close to a robot
  const PlanningInput near = prepare_planning_input(f.map, f.robots, limited);
  for (std::size_t r = 0; r < 3; ++r) EXPECT_EQ(near.robot_fields[r].data(), whole.robot_fields[r].data()) << "robot " << r;
}

}  // namespace
}  // namespace comap::planning
