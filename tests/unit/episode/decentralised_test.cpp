// An episode with a decentralised planner (the paper's ANS-DeCen setting):
// every robot maps from its own frames and plans alone on that map; the
// fused map only measures the fleet's coverage.
#include <gtest/gtest.h>

#include <map>
#include <mutex>

#include "comap/episode/environments.hpp"
#include "comap/episode/episode.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::episode {
namespace {

/// A classic planner run decentralised: the same plans, asked for one robot at a time.
class Alone final : public planning::GlobalPlanner {
 public:
  explicit Alone(const std::string& name) : inner_(planning::make_global_planner(name)) {}
  std::string name() const override { return inner_->name() + "-alone"; }
  planning::Assignment plan(const planning::PlanningInput& input) const override { return inner_->plan(input); }
  bool decentralised() const override { return true; }

 private:
  std::unique_ptr<planning::GlobalPlanner> inner_;
};

EpisodeOptions options(std::uint64_t seed, int max_steps) {
  EpisodeOptions o;
  o.planner = std::make_shared<Alone>("greedy");
  o.config.seed = seed;
  o.config.sim.threads = 1;
  o.max_steps = max_steps;
  return o;
}

const Scene& small_scene() {
  static const Scene scene = sim::generate_scene("gibson-small", 2);
  return scene;
}

const Scene& middle_scene() {
  static const Scene scene = sim::generate_scene("gibson-middle", 1);
  return scene;
}

/// Cells explored in `own` and not in `fused`.
std::size_t explored_only_in(const OccupancyMap& own, const OccupancyMap& fused) {
  std::size_t n = 0;
  const auto& a = own.explored().data();
  const auto& b = fused.explored().data();
  for (std::size_t i = 0; i < a.size(); ++i) n += a[i] && !b[i];
  return n;
}

TEST(Decentralised, EachRobotPlansAloneOnTheMapItBuiltFromItsOwnFrames) {
  Episode ep(middle_scene(), options(3, 300));
  const Alone planner("greedy");
  std::map<RobotId, std::vector<Point2>> goals;  // what each robot was given, as its inputs should remember
  int decisions = 0;
  for (;;) {
    const Decision& d = ep.step_until_decision();
    if (!d.waiting()) break;
    EXPECT_FALSE(d.input) << "a decentralised decision has no fleet input";
    if (decisions == 0) {
      ASSERT_EQ(d.robot_inputs.size(), 3u) << "every robot plans at the start";
      std::size_t sum = 0, fewest = d.robot_inputs[0].map.explored_cells();
      for (const auto& in : d.robot_inputs) {
        sum += in.map.explored_cells();
        fewest = std::min(fewest, in.map.explored_cells());
      }
      EXPECT_GE(sum, ep.map().explored_cells()) << "the fused map is the union of the robots' first views";
      EXPECT_LT(fewest, ep.map().explored_cells()) << "some robot saw less than the fleet";
    }
    for (const auto& in : d.robot_inputs) {
      ASSERT_EQ(in.robots.size(), 1u);
      const RobotId& id = in.robots[0].id;
      EXPECT_EQ(explored_only_in(in.map, ep.map()), 0u) << id << ": its own map knows a cell the fleet does not";
      EXPECT_EQ(in.past_goals, goals[id]) << id << ": it remembers its own goals, no other robot's";
      EXPECT_EQ(in.past_positions.size(), 1u);
    }
    std::vector<planning::Assignment> plans;
    for (const auto* in : d.inputs()) plans.push_back(planner.plan(*in));
    for (std::size_t k = 0; k < plans.size(); ++k)
      if (plans[k].goals[0]) goals[d.robot_inputs[k].robots[0].id].push_back(*plans[k].goals[0]);
    ep.apply(joined(plans)).value();
    ++decisions;
  }
  EXPECT_GT(decisions, 3);
  const EpisodeResult r = ep.result();
  EXPECT_EQ(r.planner, "greedy-alone");
  for (const auto& rec : r.robot_records) {
    EXPECT_EQ(rec.goals, goals[rec.id]) << rec.id;
    EXPECT_GT((rec.trajectory.back().translation() - rec.trajectory.front().translation()).norm(), 0.5) << rec.id;
  }
  EXPECT_GT(r.coverage_pct, r.coverage_curve.front());
}

TEST(Decentralised, TheDecisionsAndTheBatchedEnvironmentsPlayWhatRunPlaysSeedForSeed) {
  Episode a(small_scene(), options(7, 200));
  const EpisodeResult ran = a.run();
  Episode b(small_scene(), options(7, 200));
  const EpisodeResult again = b.run();
  EXPECT_EQ(ran.coverage_curve, again.coverage_curve);

  const Alone planner("greedy");
  Environments envs(small_scene(), options(0, 200), {7, 8}, 2);
  const auto results = envs.run(planner);
  EXPECT_EQ(results[0].steps, ran.steps);
  EXPECT_EQ(results[0].coverage_curve, ran.coverage_curve);
  EXPECT_EQ(results[0].global_plans, ran.global_plans);
  ASSERT_EQ(results[0].robot_records.size(), ran.robot_records.size());
  for (std::size_t i = 0; i < ran.robot_records.size(); ++i) {
    EXPECT_EQ(results[0].robot_records[i].trajectory, ran.robot_records[i].trajectory);
    EXPECT_EQ(results[0].robot_records[i].goals, ran.robot_records[i].goals);
  }
  EXPECT_NE(results[1].coverage_curve, ran.coverage_curve) << "another seed, another episode";
}

TEST(Decentralised, ARobotStopsWhenItsOwnMapIsCompleteAndTheLastOneEndsTheEpisode) {
  Episode ep(middle_scene(), options(3, 5000));
  const EpisodeResult r = ep.run();
  ASSERT_EQ(r.terminated_by, "no_reachable_frontier");
  EXPECT_GE(r.coverage_pct, 95.0);
  // Each robot finished on its own map: the earliest to finish stood still
  // from then on while another still moved.
  int last_move_earliest = r.steps, last_move_latest = 0;
  for (const auto& rec : r.robot_records) {
    int last = 0;
    for (std::size_t t = 1; t < rec.trajectory.size(); ++t)
      if (!(rec.trajectory[t] == rec.trajectory[t - 1])) last = static_cast<int>(t);
    last_move_earliest = std::min(last_move_earliest, last);
    last_move_latest = std::max(last_move_latest, last);
  }
  EXPECT_LT(last_move_earliest, last_move_latest);
}

TEST(Decentralised, AWrongNumberOfGoalsIsRefusedAndARobotMayLeaveWhileItsPlanIsDue) {
  Episode ep(small_scene(), options(5, 150));
  const Alone planner("greedy");
  const Decision& first = ep.step_until_decision();
  ASSERT_EQ(first.robot_inputs.size(), 3u);
  planning::Assignment two;
  two.goals = {std::nullopt, std::nullopt};
  const auto refused = ep.apply(two);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(refused.error().message.find("3 robots"), std::string::npos) << refused.error().message;

  const RobotId leaving = first.robot_inputs[1].robots[0].id;
  std::vector<planning::Assignment> plans;
  for (const auto* in : first.inputs()) plans.push_back(planner.plan(*in));
  ASSERT_TRUE(ep.remove_robot(leaving));
  ep.apply(joined(plans)).value();
  while (ep.step_until_decision().waiting()) {
    const Decision& d = ep.step_until_decision();
    for (const auto& in : d.robot_inputs) EXPECT_NE(in.robots[0].id, leaving);
    std::vector<planning::Assignment> next;
    for (const auto* in : d.inputs()) next.push_back(planner.plan(*in));
    ep.apply(joined(next)).value();
  }
  const EpisodeResult r = ep.result();
  ASSERT_EQ(r.robot_records.size(), 3u);
  for (const auto& rec : r.robot_records) EXPECT_EQ(rec.left_step >= 0, rec.id == leaving) << rec.id;
}

}  // namespace
}  // namespace comap::episode
