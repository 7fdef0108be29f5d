#include "comap/planning/local_planner.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>

#include "comap/core/result.hpp"
#include "comap/mapping/mapper.hpp"
#include "comap/planning/fleet_planner.hpp"
#include "planning_fixture.hpp"

namespace comap::planning {
namespace {

TEST(Controller, ForwardWithinTheThresholdElseTurnTowardTheWaypoint) {
  const Pose2 r(0, 0, 0);
  EXPECT_EQ(control_action(r, {1.0, 0.0}, 12.5), Action::kMoveForward);
  EXPECT_EQ(control_action(r, {1.0, std::tan(deg_to_rad(12.0))}, 12.5), Action::kMoveForward);
  EXPECT_EQ(control_action(r, {1.0, std::tan(deg_to_rad(13.0))}, 12.5), Action::kTurnLeft);
  EXPECT_EQ(control_action(r, {1.0, -0.5}, 12.5), Action::kTurnRight);
  EXPECT_EQ(control_action(r, {-1.0, 0.01}, 12.5), Action::kTurnLeft);
  EXPECT_EQ(control_action(Pose2(0, 0, std::numbers::pi / 2), {0.0, 2.0}, 12.5), Action::kMoveForward);
}

/// A 6 x 4 m room split by a wall at x = 0 with a gap at its north end.
OccupancyMap walled_room() {
  OccupancyMap m(GridGeometry{80, 60, 0.1, {-4.0, -3.0}});
  const auto& g = m.geometry();
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const Point2 c = g.cell_center({x, y});
      const bool outer = std::abs(c.x) > 3.0 || std::abs(c.y) > 2.0;
      const bool wall = std::abs(c.x) < 0.05 && c.y < 1.0;
      m.set({x, y}, outer || wall ? CellState::kOccupied : CellState::kFree);
    }
  return m;
}

class LocalPlanners : public ::testing::TestWithParam<std::string> {};

TEST_P(LocalPlanners, GoesAroundTheWallTowardTheGoal) {
  const OccupancyMap m = walled_room();
  auto planner = make_local_planner(GetParam(), {});
  const auto plan = planner->plan({&m, Pose2(-1.5, -1.0, 0), {1.5, -1.0}, {}});
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_FALSE(plan->reached);
  // The way round is north, through the gap: the waypoint lies up and not through the wall.
  EXPECT_GT(plan->waypoint.y, -1.0 + 0.1);
  EXPECT_LT(plan->waypoint.x, -0.2);
  EXPECT_NEAR((plan->waypoint - Point2{-1.5, -1.0}).norm(), 0.5, 0.15);
}

TEST_P(LocalPlanners, ReachedNearTheGoalAndClearErrorsForBadGoals) {
  const OccupancyMap m = walled_room();
  auto planner = make_local_planner(GetParam(), {});
  EXPECT_TRUE(planner->plan({&m, Pose2(1.5, -1.0, 0), {1.6, -1.1}, {}})->reached);
  const auto outside = planner->plan({&m, Pose2(1.5, -1.0, 0), {40.0, 0.0}, {}});
  ASSERT_FALSE(outside.ok());
  EXPECT_EQ(outside.error().code, ErrorCode::kOutOfRange);
  EXPECT_THAT(outside.error().message, ::testing::HasSubstr("outside the map"));
  EXPECT_FALSE(planner->plan({nullptr, Pose2(), {0, 0}, {}}).ok());
  // A goal sealed off by walls: no path, a value, not a hang.
  OccupancyMap sealed = m;
  const auto& g = sealed.geometry();
  for (int y = 0; y < g.height; ++y) sealed.set({g.world_to_cell({0.0, 0.0}).x, y}, CellState::kOccupied);
  EXPECT_EQ(planner->plan({&sealed, Pose2(-1.5, -1.0, 0), {1.5, -1.0}, {}}).error().code, ErrorCode::kUnreachable);
}

INSTANTIATE_TEST_SUITE_P(Both, LocalPlanners, ::testing::ValuesIn(local_planner_names()));

TEST(ObstacleResistance, KeepsWaypointsOffWalls) {
  // A corridor 1.2 m wide; the robot hugs its south wall.
  OccupancyMap m(GridGeometry{100, 30, 0.1, {0.0, 0.0}});
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 100; ++x) m.set({x, y}, (y < 9 || y > 20) ? CellState::kOccupied : CellState::kFree);
  LocalPlannerOptions on, off;
  off.obstacle_resistance = false;
  const LocalPlanRequest req{&m, Pose2(1.0, 1.15, 0), {9.0, 1.15}, {}};
  const auto with = make_local_planner("fmm", on)->plan(req), without = make_local_planner("fmm", off)->plan(req);
  ASSERT_TRUE(with.ok() && without.ok());
  EXPECT_GT(with->waypoint.y, without->waypoint.y + 0.05);  // pulled toward the corridor's middle (1.5 m)
}

// The fmm planner's kept fields must change nothing: over an exploration
// with a real mapper (walls appear, the other robots' bodies move through
// the fused map, goals change), a planner that keeps fields and one that
// marches every field in full give the same answer to every request.
TEST(FmmFieldReuse, SameWaypointsAsMarchingEveryStepInFull) {
  Config config;
  config.seed = 5;
  const Scene scene = sim::generate_scene("gibson-middle", 2);
  sim::FleetSim fleet(scene, config);
  mapping::Mapper mapper(scene.map_geometry(config.map.size_cells), config.mapping, config.robot);
  FleetPlannerOptions fo;
  fo.config = config;
  fo.global_planner = "greedy";
  FleetPlanner planner(fo);
  std::vector<RobotId> ids;
  for (int i = 0; i < 3; ++i) {
    ids.push_back(fleet.add_robot().value());
    ASSERT_TRUE(mapper.add_robot(ids.back(), fleet.robot(ids.back())->pose).ok());
  }
  auto observe = [&] {
    std::vector<mapping::DepthFrame> frames;
    const auto& c = fleet.camera();
    for (auto& o : fleet.observe())
      frames.push_back({o.id, o.step, o.pose, o.camera.height_m, {c.width, c.height, c.fx, c.fy, c.cx, c.cy}, std::move(o.depth)});
    mapper.integrate_all(frames);
  };
  observe();
  LocalPlannerOptions keep = LocalPlannerOptions::from(config), full = keep;
  full.reuse_fields = false;
  std::vector<std::unique_ptr<LocalPlanner>> kept, marched;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    kept.push_back(make_local_planner("fmm", keep));
    marched.push_back(make_local_planner("fmm", full));
  }
  int compared = 0;
  for (int step = 0; step < 150; ++step) {
    std::vector<RobotStatus> status;
    for (const auto& id : ids) status.push_back({id, fleet.robot(id)->pose, fleet.robot(id)->bumped});
    const auto decision = planner.decide(mapper.map(), status).value();
    if (decision.done) break;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const auto goal = planner.goal_of(ids[i]);
      if (!goal) continue;
      const LocalPlanRequest req{&mapper.map(), status[i].pose, *goal, {}};
      const auto a = kept[i]->plan(req), b = marched[i]->plan(req);
      ASSERT_EQ(a.ok(), b.ok()) << "step " << step << ", robot " << i;
      ++compared;
      if (!a.ok()) continue;
      ASSERT_EQ(a->reached, b->reached) << "step " << step << ", robot " << i;
      ASSERT_EQ(a->waypoint.x, b->waypoint.x) << "step " << step << ", robot " << i;
      ASSERT_EQ(a->waypoint.y, b->waypoint.y) << "step " << step << ", robot " << i;
    }
    std::map<RobotId, Action> actions;
    for (std::size_t i = 0; i < ids.size(); ++i) actions[ids[i]] = decision.actions[i];
    fleet.step(actions);
    observe();
  }
  long fields = 0, reused = 0;
  for (const auto& p : kept) fields += p->stats().fields, reused += p->stats().fields_reused;
  EXPECT_GT(compared, 200);
  // Both paths ran: some fields were kept, others marched again.
  EXPECT_GT(reused, 0);
  EXPECT_LT(reused, fields);
  for (const auto& p : marched) EXPECT_EQ(p->stats().fields_reused, 0);
  std::printf("fields %ld, reused %ld (%.0f %%)\n", fields, reused, 100.0 * reused / std::max(1L, fields));
}

TEST(Navigator, DrivesASimulatedRobotToItsGoal) {
  for (const auto& name : local_planner_names()) {
    SCOPED_TRACE(name);
    const auto f = testing::make_fixture("gibson-middle", 3, 1, 30.0);
    Config config;
    config.robot.actuation_noise = true;
    sim::FleetSim fleet(f.scene, config);
    const auto id = fleet.add_robot({.pose = f.robots[0].pose}).value();
    // A goal about 2.5 m away by the explorable floor.
    const auto& g = f.map.geometry();
    Point2 goal = f.robots[0].pose.translation();
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const Point2 c = g.cell_center({x, y});
        const Cell sc = f.scene.grid.world_to_cell(c);
        if (f.scene.grid.contains(sc) && f.scene.spawn_region[sc] &&
            std::abs((c - f.robots[0].pose.translation()).norm() - 2.5) < 0.05)
          goal = c;
      }
    ASSERT_GT((goal - f.robots[0].pose.translation()).norm(), 2.0);
    Navigator nav(make_local_planner(name, LocalPlannerOptions::from(config)), config.planning.controller_threshold_deg);
    OccupancyMap map = testing::explored_disc(f.scene, f.robots[0].pose.translation(), 30.0);
    bool arrived = false;
    for (int t = 0; t < 400 && !arrived; ++t) {
      const auto r = *fleet.robot(id);
      const Action a = nav.next_action(map, r.pose, r.bumped, goal, {});
      arrived = nav.at_goal() && (r.pose.translation() - goal).norm() < 0.3;
      ASSERT_FALSE(nav.last_error().has_value()) << nav.last_error()->message;
      fleet.step({{id, a}});
    }
    EXPECT_TRUE(arrived) << "ended at " << fleet.robot(id)->pose.x << ", " << fleet.robot(id)->pose.y;
  }
}

TEST(Navigator, TurnsAwayAfterBumpingSeveralTimes) {
  const OccupancyMap m = walled_room();
  Navigator nav(make_local_planner("fmm", {}), 12.5, 3);
  const Pose2 p(-0.3, -1.0, 0);
  const std::optional<Point2> goal = Point2{1.5, -1.0};
  nav.next_action(m, p, true, goal, {});
  nav.next_action(m, p, true, goal, {});
  const Action a = nav.next_action(m, p, true, goal, {});
  EXPECT_TRUE(a == Action::kTurnLeft || a == Action::kTurnRight);
  EXPECT_TRUE(nav.recovering());
  int turns = 1;
  while (nav.recovering()) {
    const Action next = nav.next_action(m, p, false, goal, {});
    turns += next == a;
  }
  EXPECT_EQ(turns, 7);
  EXPECT_EQ(nav.next_action(m, p, false, std::nullopt, {}), Action::kStop);
}

}  // namespace
}  // namespace comap::planning
