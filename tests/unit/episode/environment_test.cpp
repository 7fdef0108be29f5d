// The episode as a learning environment: reset, decisions and rewards, the
// paper's MDP, episodes stepped on threads, a planner shared by many.
#include <gtest/gtest.h>

#include <cmath>

#include "comap/episode/environments.hpp"
#include "comap/episode/episode.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::episode {
namespace {

EpisodeOptions options(const std::string& planner, std::uint64_t seed, int max_steps) {
  EpisodeOptions o;
  o.global_planner = planner;
  o.config.seed = seed;
  o.config.sim.threads = 1;
  o.max_steps = max_steps;
  return o;
}

const Scene& small_scene() {
  static const Scene scene = sim::generate_scene("gibson-small", 2);
  return scene;
}

/// Every step, pose, goal and coverage value the same.
void expect_same_episode(const EpisodeResult& a, const EpisodeResult& b) {
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.terminated_by, b.terminated_by);
  EXPECT_EQ(a.coverage_curve, b.coverage_curve);
  EXPECT_EQ(a.global_plans, b.global_plans);
  EXPECT_EQ(a.reward, b.reward);
  ASSERT_EQ(a.robot_records.size(), b.robot_records.size());
  for (std::size_t i = 0; i < a.robot_records.size(); ++i) {
    EXPECT_EQ(a.robot_records[i].id, b.robot_records[i].id);
    EXPECT_EQ(a.robot_records[i].trajectory, b.robot_records[i].trajectory) << a.robot_records[i].id;
    EXPECT_EQ(a.robot_records[i].goals, b.robot_records[i].goals) << a.robot_records[i].id;
  }
}

/// Plays an episode through the decision interface with `planner`; returns
/// every decision's reward, steps and gain.
std::vector<Decision> play(Episode& ep, const planning::GlobalPlanner& planner) {
  std::vector<Decision> seen;
  for (;;) {
    const Decision& d = ep.step_until_decision();
    seen.push_back({std::nullopt, d.steps, d.explored_m2_gained, d.reward, d.terminated, d.truncated, {}});
    if (!d.input) break;
    ep.apply(planner.plan(*d.input)).value();
  }
  return seen;
}

TEST(Environment, ResetGivesTheEpisodeAFreshOneGives) {
  Episode ep(small_scene(), options("coscan", 3, 150));
  const EpisodeResult first = ep.run();
  ep.reset(5);
  const EpisodeResult again = ep.run();
  const EpisodeResult fresh = Episode(small_scene(), options("coscan", 5, 150)).run();
  expect_same_episode(again, fresh);
  EXPECT_NE(first.robot_records[0].trajectory, again.robot_records[0].trajectory) << "the seed changed nothing";
  ep.reset(3);
  expect_same_episode(ep.run(), first);
}

TEST(Environment, TheTrajectoryGridHoldsEveryPoseAndStartsEmptyAfterAReset) {
  Episode ep(small_scene(), options("coscan", 3, 80));
  const EpisodeResult r = ep.run();
  const auto& t = ep.trajectory();
  ASSERT_EQ(t.geometry(), ep.map().geometry());
  std::size_t marked = 0;
  for (const auto v : t.data()) marked += v;
  for (const auto& robot : r.robot_records)
    for (const Pose2& p : robot.trajectory) ASSERT_EQ(t[t.geometry().world_to_cell(p.translation())], 1);
  // Each robot moved: its path marks many cells (a pose every 6.5 cm, a cell every 10 cm).
  EXPECT_GT(marked, r.robot_records[0].trajectory.size() / 4);
  ep.reset(4);
  std::size_t after_reset = 0;
  for (const auto v : ep.trajectory().data()) after_reset += v;
  EXPECT_LE(after_reset, 3u * 1u) << "only the spawn cells";
}

TEST(Environment, DecisionsPlayTheEpisodeRunPlays) {
  const auto planner = planning::make_global_planner("coscan");
  Episode ep(small_scene(), options("coscan", 4, 200));
  const auto decisions = play(ep, *planner);
  expect_same_episode(ep.result(), Episode(small_scene(), options("coscan", 4, 200)).run());
  ASSERT_GE(decisions.size(), 3u);
  EXPECT_EQ(decisions.front().steps, 0);
  EXPECT_EQ(decisions.front().reward, 0.0);
  EXPECT_TRUE(decisions.back().done());
  // Asked again once it is over: nothing more to reward.
  const Decision& after = ep.step_until_decision();
  EXPECT_FALSE(after.input);
  EXPECT_EQ(after.reward, 0.0);
  EXPECT_EQ(after.steps, 0);
  EXPECT_TRUE(after.done());
}

TEST(Environment, RewardsSumToTheExploredAreaChangeUnderEachSetting) {
  struct Setting {
    const char* name;
    double step, per_m2, cycle;
  };
  const auto planner = planning::make_global_planner("greedy");
  for (const Setting s : {Setting{"paper", -0.015, 0.005, 0.0}, Setting{"code", 0.0, 0.005, -0.02}}) {
    SCOPED_TRACE(s.name);
    EpisodeOptions o = options("greedy", 6, 5000);
    o.config.episode.step_reward = s.step;
    o.config.episode.area_reward_per_m2 = s.per_m2;
    o.config.episode.cycle_reward = s.cycle;
    Episode ep(small_scene(), o);
    const double start_m2 = ep.result().explored_m2;
    const auto decisions = play(ep, *planner);
    const EpisodeResult r = ep.result();
    double reward = 0, gained = 0;
    int steps = 0;
    for (const Decision& d : decisions) reward += d.reward, gained += d.explored_m2_gained, steps += d.steps;
    EXPECT_EQ(steps, r.steps);
    EXPECT_NEAR(gained, r.explored_m2 - start_m2, 1e-9);
    EXPECT_GT(gained, 5.0);
    const int periods = static_cast<int>(decisions.size()) - 1;  // the first decision opens the first period
    EXPECT_EQ(r.decisions, periods);
    EXPECT_NEAR(reward, s.per_m2 * gained + s.step * steps + s.cycle * periods, 1e-9);
    EXPECT_NEAR(r.reward, reward, 1e-9);
    EXPECT_TRUE(decisions.back().terminated) << r.terminated_by;
  }
}

TEST(Environment, ThePapersMdpDecidesEvery25StepsAndNeverGivesUp) {
  EpisodeOptions o = options("coscan", 7, 300);
  o.config.planning.replan_when_idle = false;
  o.config.planning.give_up_after_steps = 0;
  Episode ep(small_scene(), o);
  const auto planner = planning::make_global_planner("coscan");
  const auto decisions = play(ep, *planner);
  ASSERT_GE(decisions.size(), 3u);
  for (std::size_t k = 1; k + 1 < decisions.size(); ++k) EXPECT_EQ(decisions[k].steps, 25) << "decision " << k;
  EXPECT_EQ(ep.result().goals_given_up, 0);
}

TEST(Environment, EpisodesSteppedOnThreadsRepeatTheSameSeedsSteppedOneByOne) {
  const std::vector<std::uint64_t> seeds{11, 12, 13, 14};
  const EpisodeOptions o = options("coscan", 0, 120);
  Environments envs(small_scene(), o, seeds, 2);
  const auto planner = planning::make_global_planner("coscan");
  const auto together = envs.run(*planner);
  ASSERT_EQ(together.size(), seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    SCOPED_TRACE("seed " + std::to_string(seeds[i]));
    EpisodeOptions one = o;
    one.config.seed = seeds[i];
    expect_same_episode(together[i], Episode(small_scene(), one).run());
  }
  // And again after a reset of each, on the same pool.
  for (std::size_t i = 0; i < envs.size(); ++i) envs[i].reset(seeds[i] + 100);
  const auto next = envs.run(*planner);
  EpisodeOptions one = o;
  one.config.seed = seeds[2] + 100;
  expect_same_episode(next[2], Episode(small_scene(), one).run());
}

TEST(Environment, OnePlannerSharedByTwoEpisodesPlansAsTwoBuiltByName) {
  const std::shared_ptr<const planning::GlobalPlanner> shared = planning::make_global_planner("coscan");
  EpisodeOptions a = options("coscan", 21, 150), b = options("coscan", 22, 150);
  a.planner = b.planner = shared;
  Episode ea(small_scene(), a), eb(small_scene(), b);
  // Interleaved step by step: whoever plans first changes nothing for the other.
  while (!ea.done() || !eb.done()) ea.step(), eb.step();
  a.planner = b.planner = nullptr;
  expect_same_episode(ea.result(), Episode(small_scene(), a).run());
  expect_same_episode(eb.result(), Episode(small_scene(), b).run());
}

TEST(Environment, ARobotThatLeftKeepsItsHistoryInTheNextInputs) {
  Episode ep(small_scene(), options("greedy", 9, 400));
  const auto planner = planning::make_global_planner("greedy");
  for (int k = 0; k < 3; ++k) {
    const Decision& d = ep.step_until_decision();
    ASSERT_TRUE(d.input);
    ep.apply(planner->plan(*d.input)).value();
  }
  const RobotId leaving = ep.sim().robot_ids()[1];
  ep.step();  // a step into the cycle, so that the leaving robot's three positions are all there were
  ASSERT_TRUE(ep.remove_robot(leaving));
  const Decision& d = ep.step_until_decision();  // a robot left: a plan is due at once
  ASSERT_TRUE(d.input);
  ASSERT_EQ(d.input->robots.size(), 2u);
  EXPECT_EQ(d.input->departed_positions.size(), 3u);
  for (const auto& p : d.input->past_positions) EXPECT_EQ(p.size(), 3u);
  EXPECT_EQ(d.steps, 1);
}

TEST(Environment, AnAssignmentForTheWrongFleetIsRefusedAndTheDecisionStays) {
  Episode ep(small_scene(), options("coscan", 8, 100));
  const Decision& d = ep.step_until_decision();
  ASSERT_TRUE(d.input);
  planning::Assignment wrong;
  wrong.goals.resize(1);
  wrong.nodes.resize(1, -1);
  wrong.reasons.resize(1);
  const auto refused = ep.apply(wrong);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("1 goals for 3 robots"), std::string::npos) << refused.error().message;
  EXPECT_TRUE(ep.step_until_decision().input) << "the decision is still waiting";
  EXPECT_FALSE(Episode(small_scene(), options("coscan", 8, 100)).apply(wrong)) << "no decision handed out yet";
}

}  // namespace
}  // namespace comap::episode
