#include "comap/sim/fleet_sim.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>
#include <string>

#include "comap/core/result.hpp"

#include "comap/sim/scene_analysis.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::sim {
namespace {

/// A 6 x 4 m room, inner faces at x = -4 and 2, y = -2 and 2, and a table
/// whose top (0.70-0.74 m) spans x in [-3, -2] with legs at its corners only.
Scene room_with_table() {
  return scene_from_boxes("room", {{-4.1, -2.1, 0, 2.1, -2.0, 2.5},
                                   {-4.1, 2.0, 0, 2.1, 2.1, 2.5},
                                   {-4.1, -2.0, 0, -4.0, 2.0, 2.5},
                                   {2.0, -2.0, 0, 2.1, 2.0, 2.5},
                                   {-3.0, -0.6, 0.70, -2.0, 0.6, 0.74},
                                   {-3.0, -0.6, 0, -2.95, -0.55, 0.70},
                                   {-2.05, -0.6, 0, -2.0, -0.55, 0.70},
                                   {-3.0, 0.55, 0, -2.95, 0.6, 0.70},
                                   {-2.05, 0.55, 0, -2.0, 0.6, 0.70}});
}

Config quiet_config(std::uint64_t seed = 1) {
  Config c;
  c.seed = seed;
  c.robot.actuation_noise = false;
  return c;
}

TEST(FleetSim, ForwardAndTurnMoveExactlyTheirStepWithoutNoise) {
  FleetSim sim(room_with_table(), quiet_config());
  const auto id = sim.add_robot({.pose = Pose2(0, 0, 0)}).value();
  sim.step({{id, Action::kMoveForward}});
  EXPECT_NEAR(sim.robot(id)->pose.x, 0.065, 1e-4);
  EXPECT_NEAR(sim.robot(id)->pose.y, 0.0, 1e-4);
  EXPECT_FALSE(sim.robot(id)->bumped);
  sim.step({{id, Action::kTurnLeft}});
  EXPECT_NEAR(sim.robot(id)->pose.theta, deg_to_rad(12.5), 1e-4);
  sim.step({{id, Action::kTurnRight}});
  sim.step({{id, Action::kTurnRight}});
  EXPECT_NEAR(sim.robot(id)->pose.theta, deg_to_rad(-12.5), 1e-4);
  sim.step({});  // no action: stop
  EXPECT_NEAR(sim.robot(id)->pose.x, 0.065, 1e-4);
  EXPECT_EQ(sim.step_count(), 5);
}

TEST(FleetSim, NoiseChangesTheStepButKeepsItsMean) {
  Config c;
  FleetSim sim(room_with_table(), c);
  const auto id = sim.add_robot({.pose = Pose2(-1.5, 0, 0)}).value();
  for (int i = 0; i < 40; ++i) sim.step({{id, Action::kMoveForward}});
  const double travelled = sim.robot(id)->pose.x + 1.5;
  EXPECT_NE(travelled, 40 * 0.065);
  EXPECT_NEAR(travelled, 40 * 0.065, 0.15);
}

TEST(FleetSim, RobotDrivenIntoAWallStopsAndReportsABump) {
  FleetSim sim(room_with_table(), quiet_config());
  const auto id = sim.add_robot({.pose = Pose2(1.0, 0, 0)}).value();
  bool bumped_early = false;
  for (int i = 0; i < 10; ++i) {  // 0.65 m: the body reaches the wall (1 + 0.18 + 0.65 > 2) on the last steps
    sim.step({{id, Action::kMoveForward}});
    if (i < 8) bumped_early |= sim.robot(id)->bumped;
  }
  EXPECT_FALSE(bumped_early);
  for (int i = 0; i < 10; ++i) sim.step({{id, Action::kMoveForward}});
  const auto r = *sim.robot(id);
  EXPECT_TRUE(r.bumped);
  EXPECT_LE(r.pose.x, 2.0 - 0.18 + 0.005);  // stopped at the wall, not through it
  EXPECT_GT(r.pose.x, 2.0 - 0.18 - 0.07);
  sim.step({{id, Action::kTurnLeft}});
  EXPECT_FALSE(sim.robot(id)->bumped);  // turning in place touches nothing
}

TEST(FleetSim, DrivesUnderATableTopButNotThroughItsLegs) {
  FleetSim sim(room_with_table(), quiet_config());
  const auto id = sim.add_robot({.pose = Pose2(-1.5, 0, std::numbers::pi)}).value();
  for (int i = 0; i < 20; ++i) {
    sim.step({{id, Action::kMoveForward}});
    EXPECT_FALSE(sim.robot(id)->bumped) << "step " << i;
  }
  EXPECT_LT(sim.robot(id)->pose.x, -2.5);  // under the top
  const auto leg = sim.add_robot({.pose = Pose2(-1.5, -0.575, std::numbers::pi)}).value();
  for (int i = 0; i < 10; ++i) sim.step({{leg, Action::kMoveForward}});
  EXPECT_TRUE(sim.robot(leg)->bumped);
  EXPECT_GT(sim.robot(leg)->pose.x, -2.0 + 0.18 - 0.07);
}

TEST(FleetSim, TwoRobotsNeverOverlap) {
  FleetSim sim(room_with_table(), quiet_config());
  const auto a = sim.add_robot({.pose = Pose2(-1.0, 0.02, 0)}).value();
  const auto b = sim.add_robot({.pose = Pose2(1.0, -0.02, std::numbers::pi)}).value();
  bool bumped = false;
  for (int i = 0; i < 30; ++i) {
    sim.step({{a, Action::kMoveForward}, {b, Action::kMoveForward}});
    const double gap = (sim.robot(a)->pose.translation() - sim.robot(b)->pose.translation()).norm();
    EXPECT_GE(gap, 2 * 0.18 - 0.01) << "step " << i;
    bumped |= sim.robot(a)->bumped;
  }
  EXPECT_TRUE(bumped);
}

TEST(FleetSim, CameraSeesAnotherRobot) {
  FleetSim sim(room_with_table(), quiet_config());
  const auto a = sim.add_robot({.pose = Pose2(0, 0, 0)}).value();
  const auto obs_alone = sim.observe();
  sim.add_robot({.pose = Pose2(1.0, 0, 0)}).value();
  const auto obs = sim.observe();
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_EQ(obs[0].id, a);
  const int centre = 50 * sim.camera().width + sim.camera().width / 2;
  EXPECT_NEAR(obs[0].depth[centre], 0.82, 0.01);
  EXPECT_GT(obs_alone[0].depth[centre], 1.5);
  EXPECT_EQ(obs[0].camera.height_m, 0.5);
}

TEST(FleetSim, TracesDepthOnlyAsFarAsTheMapperReadsUnlessAskedForTheCamerasRange) {
  for (const std::string reach : {"mapping", "camera"}) {
    SCOPED_TRACE(reach);
    Config c = quiet_config();
    c.sim.depth_reach = reach;
    FleetSim sim(room_with_table(), c);
    sim.add_robot({.pose = Pose2(0, 0, 0)}).value();                  // the wall at x = 2 ahead
    sim.add_robot({.pose = Pose2(1.0, 1.5, std::numbers::pi)}).value();            // the wall at x = -4, 5 m ahead
    const auto obs = sim.observe();
    const int w = sim.camera().width;
    const auto pixel = [&](int robot, int row) { return obs[robot].depth[row * w + w / 2]; };
    const bool whole = reach == "camera";
    EXPECT_NEAR(pixel(0, 48), 2.0, 0.01);                             // within both reaches
    // 8 rows above the centre the ray meets the wall at 0.81 m, above the
    // mapper's band (0.58 m): not traced that far for the mapper.
    EXPECT_NEAR(pixel(0, 40), whole ? 2.0 : 0.0, 0.01);
    EXPECT_NEAR(pixel(1, 48), whole ? 5.0 : 0.0, 0.01);               // beyond mapping.range_m (3.2 m)
  }
}

TEST(FleetSim, SpawnsWithinTheSpawnRadiusWithoutOverlap) {
  const Scene scene = generate_scene("gibson-large", 2);
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    FleetSim sim(scene, quiet_config(seed));
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(sim.add_robot().ok());
    const auto ids = sim.robot_ids();
    for (std::size_t i = 0; i < ids.size(); ++i)
      for (std::size_t j = i + 1; j < ids.size(); ++j) {
        const double d = (sim.robot(ids[i])->pose.translation() - sim.robot(ids[j])->pose.translation()).norm();
        EXPECT_LE(d, 3.0 + 1e-9);  // geodesic <= 3 m implies straight-line <= 3 m
        EXPECT_GE(d, 2 * 0.18);
      }
  }
}

TEST(FleetSim, RobotsJoinAndLeaveMidRun) {
  FleetSim sim(generate_scene("gibson-middle", 1), quiet_config());
  const auto a = sim.add_robot().value();
  const auto b = sim.add_robot({.id = RobotId("scout")}).value();
  EXPECT_EQ(b.str(), "scout");
  for (int i = 0; i < 5; ++i) sim.step({{a, Action::kMoveForward}, {b, Action::kTurnLeft}});
  ASSERT_TRUE(sim.remove_robot(a).ok());
  EXPECT_FALSE(sim.robot(a).has_value());
  const auto c = sim.add_robot({.near = b}).value();
  EXPECT_NE(c, a);
  for (int i = 0; i < 5; ++i) sim.step({{b, Action::kMoveForward}, {c, Action::kMoveForward}});
  EXPECT_EQ(sim.robot_count(), 2u);
  EXPECT_EQ(sim.robot(c)->steps_alive, 5);
  EXPECT_EQ(sim.robot(b)->steps_alive, 10);
  EXPECT_EQ(sim.observe().size(), 2u);
  const auto report = sim.step({{a, Action::kMoveForward}});
  ASSERT_EQ(report.unknown_ids.size(), 1u);
  EXPECT_EQ(report.unknown_ids[0], a);
}

TEST(FleetSim, BadSpawnsAndRemovalsAreClearErrors) {
  FleetSim sim(room_with_table(), quiet_config());
  const auto a = sim.add_robot({.id = RobotId("r1"), .pose = Pose2(0, 0, 0)}).value();
  auto dup = sim.add_robot({.id = RobotId("r1")});
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.error().code, ErrorCode::kAlreadyExists);
  auto on_robot = sim.add_robot({.pose = Pose2(0.2, 0, 0)});
  ASSERT_FALSE(on_robot.ok());
  EXPECT_THAT(on_robot.error().message, ::testing::HasSubstr("overlaps robot 'r1'"));
  auto in_wall = sim.add_robot({.pose = Pose2(2.05, 0, 0)});
  ASSERT_FALSE(in_wall.ok());
  EXPECT_THAT(in_wall.error().message, ::testing::HasSubstr("obstacle"));
  EXPECT_FALSE(sim.add_robot({.pose = Pose2(40, 0, 0)}).ok());
  EXPECT_FALSE(sim.add_robot({.pose = Pose2(std::nan(""), 0, 0)}).ok());
  EXPECT_FALSE(sim.add_robot({.id = RobotId("")}).ok());
  EXPECT_EQ(sim.add_robot({.near = RobotId("ghost")}).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(sim.remove_robot(RobotId("ghost")).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(sim.robot_count(), 1u);
  EXPECT_TRUE(sim.robot(a).has_value());
}

/// 150 random steps with 3 robots on `sim` from its current state: every pose and the last depth images.
std::pair<std::vector<Pose2>, std::vector<DepthImage>> seeded_steps(FleetSim& sim, std::uint64_t seed) {
  for (int i = 0; i < 3; ++i) sim.add_robot().value();
  Rng actions(seed + 100);
  std::vector<Pose2> poses;
  for (int t = 0; t < 150; ++t) {
    std::map<RobotId, Action> act;
    for (const auto& id : sim.robot_ids()) act[id] = static_cast<Action>(actions.uniform_int(1, 3));
    sim.step(act);
    for (const auto& id : sim.robot_ids()) poses.push_back(sim.robot(id)->pose);
  }
  std::vector<DepthImage> depth;
  for (auto& o : sim.observe()) depth.push_back(o.depth);
  return {poses, depth};
}

std::pair<std::vector<Pose2>, std::vector<DepthImage>> seeded_run(std::uint64_t seed) {
  Config c;
  c.seed = seed;
  FleetSim sim(generate_scene("gibson-middle", 4), c);
  return seeded_steps(sim, seed);
}

TEST(FleetSim, SameSeedGivesIdenticalRuns) {
  const auto a = seeded_run(3), b = seeded_run(3), c = seeded_run(4);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_NE(a.first, c.first);
}

TEST(FleetSim, AResetSimulatorRunsAsAFreshOneWithThatSeed) {
  Config c;
  c.seed = 9;
  FleetSim sim(generate_scene("gibson-middle", 4), c);
  (void)seeded_steps(sim, 9);  // an episode that leaves robots, contacts and caches behind
  sim.reset(3);
  EXPECT_EQ(sim.robot_count(), 0u);
  EXPECT_EQ(sim.step_count(), 0);
  const auto again = seeded_steps(sim, 3);
  const auto fresh = seeded_run(3);
  EXPECT_EQ(again.first, fresh.first);
  EXPECT_EQ(again.second, fresh.second);
  EXPECT_EQ(sim.robot_ids()[0], RobotId("robot_0")) << "names start again from robot_0";
}

}  // namespace
}  // namespace comap::sim
