// BehaviourMeter: how a fleet moved, on hand-made steps whose counts are known.
#include "comap/episode/behaviour.hpp"

#include <gtest/gtest.h>

namespace comap::episode {
namespace {

// A 10 m x 10 m floor at 0.05 m: 20 x 20 cells of 0.5 m.
GridGeometry floor10() { return GridGeometry{200, 200, 0.05, {0.0, 0.0}}; }

const RobotId kA{"a"}, kB{"b"};

TEST(BehaviourMeter, ARobotRetracingItsPathBacktracksAndAnotherOnItOverlaps) {
  BehaviourMeter m(floor10());
  const std::optional<Point2> far = Point2{9.0, 9.0};
  // a: 0.25 -> 0.75 -> 1.25 -> 1.75 along x (three new cells), then back twice.
  const double xs[] = {0.25, 0.75, 1.25, 1.75, 1.25, 0.75};
  for (int i = 0; i + 1 < 6; ++i) m.add(kA, {xs[i], 0.25}, {xs[i + 1], 0.25}, far);
  EXPECT_EQ(m.behaviour().cell_entries, 5);
  EXPECT_EQ(m.behaviour().backtrack_entries, 2);
  EXPECT_EQ(m.behaviour().overlap_entries, 0);
  // b starts in a's first cell and drives the same way: every cell it enters a entered first.
  for (int i = 0; i + 1 < 4; ++i) m.add(kB, {xs[i], 0.25}, {xs[i + 1], 0.25}, far);
  EXPECT_EQ(m.behaviour().cell_entries, 8);
  EXPECT_EQ(m.behaviour().overlap_entries, 3);
  EXPECT_EQ(m.behaviour().backtrack_entries, 2);
  EXPECT_NEAR(m.behaviour().path_m, 8 * 0.5, 1e-12);
  EXPECT_NEAR(m.behaviour().overlap_pct(), 100.0 * 3 / 8, 1e-12);
  // Moving within a cell enters nothing.
  m.add(kA, {0.70, 0.25}, {0.80, 0.30}, far);
  EXPECT_EQ(m.behaviour().cell_entries, 8);
}

TEST(BehaviourMeter, IdleIsNoGoalOrStandingAtIt) {
  BehaviourMeter m(floor10(), 0.5, 0.25);
  m.add(kA, {1, 1}, {1, 1}, std::nullopt);                 // no goal
  m.add(kA, {1, 1}, {1, 1}, Point2{1.2, 1.0});             // within 0.25 m of it: at the goal
  m.add(kA, {1, 1}, {1.05, 1}, Point2{3.0, 1.0});          // on its way
  EXPECT_EQ(m.behaviour().robot_steps, 3);
  EXPECT_EQ(m.behaviour().idle_robot_steps, 2);
  EXPECT_NEAR(m.behaviour().idle_pct(), 200.0 / 3, 1e-12);
}

TEST(BehaviourMeter, AGoalReplacedOrDroppedBeforeItWasReachedIsASwitch) {
  BehaviourMeter m(floor10(), 0.5, 0.25);
  const Point2 g1{5, 5}, g2{8, 2}, g3{1, 8};
  m.add(kA, {1, 1}, {1.1, 1}, g1);
  m.add(kA, {1.1, 1}, {1.2, 1}, g1);  // the same goal: no switch
  m.add(kA, {1.2, 1}, {1.3, 1}, g2);  // replaced 4 m short of g1
  EXPECT_EQ(m.behaviour().goal_switches, 1);
  m.add(kA, {7.9, 2}, {8.0, 2}, g2);        // arrives
  m.add(kA, {8.0, 2}, {8.0, 2}, g3);        // a new goal once there: not a switch
  m.add(kA, {8.0, 2}, {8.0, 2.1}, std::nullopt);  // g3 dropped on the way
  EXPECT_EQ(m.behaviour().goal_switches, 2);
  m.add(kA, {8.0, 2.1}, {8.0, 2.1}, g1);    // from no goal to one: not a switch
  EXPECT_EQ(m.behaviour().goal_switches, 2);
  EXPECT_NEAR(m.behaviour().switches_per_100_steps(), 100.0 * 2 / 7, 1e-12);
}

TEST(BehaviourMeter, PositionsOffTheFloorCountInItsBorderCells) {
  BehaviourMeter m(floor10());
  m.add(kA, {9.9, 9.9}, {10.4, 9.9}, std::nullopt);  // leaves the grid: stays in the border cell
  EXPECT_EQ(m.behaviour().cell_entries, 0);
  EXPECT_EQ(Behaviour{}.overlap_pct(), 0.0);  // nothing entered: 0, not NaN
}

}  // namespace
}  // namespace comap::episode
