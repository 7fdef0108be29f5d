#include "comap/planning/fmm.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "comap/core/result.hpp"

namespace comap::planning {
namespace {

GridMap<std::uint8_t> open_grid(int w, int h) { return GridMap<std::uint8_t>(GridGeometry{w, h, 0.1, {0, 0}}, 1); }

TEST(FastMarching, OpenSpaceDistancesAreNearlyEuclidean) {
  const auto pass = open_grid(200, 200);
  FastMarching fm;
  const auto d = fm.solve(pass, {{100, 100}});
  EXPECT_EQ(d(100, 100), 0.0f);
  for (int y = 0; y < 200; y += 7)
    for (int x = 0; x < 200; x += 7) {
      const double exact = 0.1 * std::hypot(x - 100, y - 100);
      if (exact < 1.0) continue;
      // First-order marching is least accurate next to a point source.
      EXPECT_NEAR(d(x, y), exact, (exact < 3.0 ? 0.03 : 0.02) * exact) << x << ", " << y;
    }
  // Along the axes the scheme is exact.
  EXPECT_NEAR(d(180, 100), 8.0, 1e-4);
  EXPECT_NEAR(d(100, 20), 8.0, 1e-4);
}

TEST(FastMarching, GoesAroundWallsAndNeverThroughThem) {
  auto pass = open_grid(100, 100);
  for (int y = 0; y < 90; ++y) pass(50, y) = 0;  // a wall with a gap at the top
  FastMarching fm;
  const auto d = fm.solve(pass, {{40, 10}});
  EXPECT_EQ(d(50, 10), kUnreachable);
  // Around the wall's end (50, 89): at least the two straight legs via the gap.
  const double around = 0.1 * (std::hypot(10, 80) + std::hypot(10, 80));
  EXPECT_GE(d(60, 10), around * 0.99);
  EXPECT_LE(d(60, 10), around * 1.05);
}

TEST(FastMarching, DiagonalGapsBetweenTouchingCornersAreClosed) {
  auto pass = open_grid(20, 20);
  // A diagonal wall of single cells touching at corners, from corner to corner.
  for (int i = 0; i < 20; ++i) pass(i, i) = 0;
  FastMarching fm;
  const auto d = fm.solve(pass, {{15, 2}});
  EXPECT_EQ(d(2, 15), kUnreachable);
  EXPECT_TRUE(std::isfinite(d(18, 5)));
}

TEST(FastMarching, SeveralSourcesAndTheDistanceLimit) {
  const auto pass = open_grid(100, 10);
  FastMarching fm;
  const auto d = fm.solve(pass, {{0, 5}, {99, 5}});
  EXPECT_NEAR(d(49, 5), 4.9, 1e-4);
  EXPECT_NEAR(d(60, 5), 3.9, 1e-4);
  const auto near = fm.solve(pass, {{0, 5}}, 2.0f);
  EXPECT_NEAR(near(20, 5), 2.0, 1e-4);
  EXPECT_EQ(near(30, 5), kUnreachable);
}

TEST(FastMarching, ASourceOnABlockedCellStillSpreads) {
  auto pass = open_grid(30, 30);
  pass(10, 10) = 0;  // the robot stands on an inflated cell
  FastMarching fm;
  const auto d = fm.solve(pass, {{10, 10}});
  EXPECT_EQ(d(10, 10), 0.0f);
  EXPECT_NEAR(d(20, 10), 1.0, 1e-4);
}

TEST(FastMarching, NoPassableCellAndNoSourceGiveAnUnreachableField) {
  const GridMap<std::uint8_t> closed(GridGeometry{10, 10, 0.1, {0, 0}}, 0);
  FastMarching fm;
  const auto d = fm.solve(closed, {});
  for (float v : d.data()) EXPECT_EQ(v, kUnreachable);
  const auto outside = fm.solve(open_grid(10, 10), {{50, 50}});
  for (float v : outside.data()) EXPECT_EQ(v, kUnreachable);
}

TEST(PassableCells, InflatesObstaclesByTheRobotRadiusAndTreatsUnknownByFlag) {
  OccupancyMap m(GridGeometry{40, 40, 0.1, {0, 0}});
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 20; ++x) m.set({x, y}, CellState::kFree);
  m.set({10, 20}, CellState::kOccupied);
  const auto with_unknown = passable_cells(m, {0.18, true});
  // Blocked where a 0.18 m disc around the cell's centre touches the occupied cell's square.
  EXPECT_FALSE(with_unknown(10, 20));
  EXPECT_FALSE(with_unknown(12, 20));  // the square's near edge is 0.15 m away
  EXPECT_FALSE(with_unknown(12, 21));  // 0.158 m
  EXPECT_TRUE(with_unknown(12, 22));   // 0.212 m
  EXPECT_TRUE(with_unknown(13, 20));   // 0.25 m
  EXPECT_TRUE(with_unknown(30, 30));   // unknown counts as passable
  const auto known_only = passable_cells(m, {0.18, false});
  EXPECT_FALSE(known_only(30, 30));
  EXPECT_TRUE(known_only(5, 5));
}

TEST(ObstacleResistance, AmplifiesDistancesNearObstaclesAsEquationSeven) {
  OccupancyMap m(GridGeometry{20, 1, 0.1, {0, 0}});
  m.set({0, 0}, CellState::kOccupied);
  const auto d_o = obstacle_distance_cells(m, 4.0f);
  EXPECT_NEAR(d_o(0, 0), 0.0, 1e-6);
  EXPECT_NEAR(d_o(2, 0), 2.0, 1e-4);
  EXPECT_NEAR(d_o(10, 0), 4.0, 1e-6);  // capped at tau
  GridMap<float> field(m.geometry(), 1.0f);
  field(19, 0) = kUnreachable;
  apply_obstacle_resistance(field, d_o, 0.001, 4.0, 0.25);
  EXPECT_NEAR(field(2, 0), 1.0 / (0.001 + 2.0 * 0.25), 1e-4);
  EXPECT_NEAR(field(10, 0), 1.0 / (0.001 + 4.0 * 0.25), 1e-4);
  EXPECT_EQ(field(19, 0), kUnreachable);
  GridMap<float> other(GridGeometry{5, 5, 0.1, {0, 0}}, 1.0f);
  EXPECT_THROW(apply_obstacle_resistance(other, d_o, 0.001, 4, 0.25), Exception);
}

TEST(ObstacleDistance, IsTheEuclideanDistanceToTheNearestOccupiedCellCapped) {
  OccupancyMap m(GridGeometry{12, 12, 0.1, {0, 0}});
  m.set({3, 3}, CellState::kOccupied);
  m.set({9, 4}, CellState::kOccupied);
  EXPECT_DOUBLE_EQ(obstacle_distance_at(m, {3, 3}, 4.0), 0.0);
  EXPECT_DOUBLE_EQ(obstacle_distance_at(m, {5, 4}, 4.0), std::sqrt(5.0));  // exact, not a fast-marching estimate
  EXPECT_DOUBLE_EQ(obstacle_distance_at(m, {6, 3}, 4.0), 3.0);             // nearer (3, 3) than (9, 4)
  EXPECT_DOUBLE_EQ(obstacle_distance_at(m, {3, 10}, 4.0), 4.0);            // capped
  EXPECT_DOUBLE_EQ(obstacle_distance_at(m, {0, 0}, 2.5), 2.5);             // the window reaches off the map
  // The whole-map field is the same definition at every cell.
  const auto field = obstacle_distance_cells(m, 4.0f);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 12; ++x)
      EXPECT_FLOAT_EQ(field(x, y), static_cast<float>(obstacle_distance_at(m, {x, y}, 4.0))) << x << ", " << y;
}

}  // namespace
}  // namespace comap::planning
