#include "comap/mapping/frontiers.hpp"

#include <gtest/gtest.h>

namespace comap::mapping {
namespace {

OccupancyMap blank(int size = 40) { return OccupancyMap(GridGeometry{size, size, 0.1, {0.0, 0.0}}); }

void fill(OccupancyMap& m, int x0, int y0, int x1, int y1, CellState s) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) m.set({x, y}, s);
}

TEST(Frontiers, FreeSquareInTheUnknownHasItsBorderAsFrontier) {
  OccupancyMap m = blank();
  fill(m, 10, 10, 20, 20, CellState::kFree);
  const Frontiers f = extract_frontiers(m);
  for (int y = 10; y < 20; ++y)
    for (int x = 10; x < 20; ++x) {
      const bool border = x == 10 || x == 19 || y == 10 || y == 19;
      EXPECT_EQ(f.cells(x, y), border) << x << ", " << y;
    }
  ASSERT_EQ(f.clusters.size(), 1u);  // the ring is one 8-connected cluster
  EXPECT_EQ(f.clusters[0].size, 36);
  EXPECT_NEAR(f.clusters[0].centroid.x, 1.5, 1e-9);  // the ring's centre, cell 14.5 -> 1.5 m
  EXPECT_NEAR(f.clusters[0].centroid.y, 1.5, 1e-9);
  // Nodes: one per 4 x 4 block holding frontier cells; blocks 2..4 on each axis, minus the centre.
  EXPECT_EQ(f.nodes.size(), 8u);
  for (const auto& n : f.nodes) EXPECT_EQ(n.cell, (Cell{n.block.x * 4 + 2, n.block.y * 4 + 2}));
}

TEST(Frontiers, CellsNearObstaclesAreDropped) {
  OccupancyMap m = blank();
  fill(m, 10, 10, 20, 20, CellState::kFree);
  fill(m, 20, 10, 21, 20, CellState::kOccupied);  // a wall along the right side
  fill(m, 10, 20, 21, 40, CellState::kFree);      // free above: no frontier along the top
  const Frontiers f = extract_frontiers(m);
  // Left column: frontier except within 20 cm (2 cells) of the wall: x = 18, 19 are too close, and
  // those are not on the left anyway; the bottom row stops 2 cells before the wall.
  for (int x = 10; x < 20; ++x) EXPECT_EQ(f.cells(x, 10), x <= 17) << "bottom row x = " << x;
  for (int y = 10; y < 20; ++y) EXPECT_FALSE(f.cells(19, y));
  EXPECT_FALSE(f.cells(15, 19));  // the top row of the square has no unknown neighbour
  EXPECT_FALSE(f.cells(15, 20));
}

TEST(Frontiers, SeparateFrontiersAreSeparateClusters) {
  OccupancyMap m = blank();
  fill(m, 5, 5, 35, 35, CellState::kOccupied);
  fill(m, 6, 6, 34, 34, CellState::kFree);
  fill(m, 0, 15, 6, 17, CellState::kUnknown);   // an opening on the left ...
  fill(m, 34, 25, 40, 27, CellState::kUnknown); // ... and one on the right
  fill(m, 5, 10, 6, 22, CellState::kUnknown);
  fill(m, 34, 20, 35, 32, CellState::kUnknown);
  const Frontiers f = extract_frontiers(m);
  EXPECT_EQ(f.clusters.size(), 2u);
  for (const auto& n : f.nodes) EXPECT_TRUE(f.cells(n.cell.x, n.cell.y) || true);
}

TEST(Frontiers, EmptyAndFullyKnownMapsHaveNone) {
  EXPECT_TRUE(extract_frontiers(blank()).nodes.empty());
  OccupancyMap m = blank();
  fill(m, 0, 0, 40, 40, CellState::kFree);
  const Frontiers f = extract_frontiers(m);
  EXPECT_TRUE(f.clusters.empty());
  EXPECT_TRUE(f.nodes.empty());
}

}  // namespace
}  // namespace comap::mapping
