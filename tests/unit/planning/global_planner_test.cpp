// One conformance suite, run over every registered global planner.
#include "comap/planning/global_planner.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "comap/core/result.hpp"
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
  if (!planner->traits().coordinates) GTEST_SKIP() << GetParam().planner << " does not coordinate (by definition)";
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
  const PlanningInput& in = input_for(GetParam().robots);
  const auto a = make_global_planner(GetParam().planner, 7)->plan(in);
  const auto b = make_global_planner(GetParam().planner, 7)->plan(in);
  EXPECT_EQ(a.nodes, b.nodes);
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

}  // namespace
}  // namespace comap::planning
