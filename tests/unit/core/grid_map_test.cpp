#include "comap/core/grid_map.hpp"

#include <gtest/gtest.h>

#include "comap/core/occupancy_map.hpp"
#include "comap/core/rng.hpp"

namespace comap {
namespace {

const GridGeometry kPaperGrid{480, 480, 0.1, {-24.0, -24.0}};

TEST(GridGeometry, WorldToCellRoundTripsThroughCellCentres) {
  for (int y = 0; y < kPaperGrid.height; y += 7)
    for (int x = 0; x < kPaperGrid.width; x += 5) {
      const Cell c{x, y};
      EXPECT_EQ(kPaperGrid.world_to_cell(kPaperGrid.cell_center(c)), c);
    }
}

TEST(GridGeometry, PointsFallInTheCellThatCoversThem) {
  Rng rng(3);
  for (int i = 0; i < 10000; ++i) {
    const Point2 p{rng.uniform(-24, 24), rng.uniform(-24, 24)};
    const Cell c = kPaperGrid.world_to_cell(p);
    ASSERT_TRUE(kPaperGrid.contains(c));
    const Point2 centre = kPaperGrid.cell_center(c);
    EXPECT_LE(std::abs(p.x - centre.x), 0.05 + 1e-9);
    EXPECT_LE(std::abs(p.y - centre.y), 0.05 + 1e-9);
  }
}

TEST(GridGeometry, OutsideAndNegativeCoordinatesFloorCorrectly) {
  EXPECT_EQ(kPaperGrid.world_to_cell({-24.05, 0.0}).x, -1);  // floor, not truncation toward zero
  EXPECT_FALSE(kPaperGrid.contains(kPaperGrid.world_to_cell({-24.05, 0.0})));
  EXPECT_FALSE(kPaperGrid.contains(kPaperGrid.world_to_cell({24.0, 0.0})));
  EXPECT_TRUE(kPaperGrid.contains(kPaperGrid.world_to_cell({23.99, 23.99})));
}

TEST(GridGeometry, IndexRoundTrips) {
  for (std::size_t i = 0; i < kPaperGrid.cell_count(); i += 997)
    EXPECT_EQ(kPaperGrid.index(kPaperGrid.cell_of_index(i)), i);
}

TEST(GridGeometry, RejectsBadSizes) {
  EXPECT_THROW(GridMap<int>(GridGeometry{0, 10, 0.1, {}}), std::invalid_argument);
  EXPECT_THROW(GridMap<int>(GridGeometry{10, 10, -0.1, {}}), std::invalid_argument);
  EXPECT_THROW(GridMap<int>(GridGeometry{10, 10, std::nan(""), {}}), std::invalid_argument);
}

TEST(GridMap, AtChecksBounds) {
  GridMap<float> g(GridGeometry{4, 3, 0.5, {}}, 1.5f);
  EXPECT_EQ(g.at({3, 2}), 1.5f);
  g.at({1, 2}) = 7.0f;
  EXPECT_EQ(g(1, 2), 7.0f);
  EXPECT_EQ(g.data()[2 * 4 + 1], 7.0f);  // row-major, y rows of width cells
  EXPECT_THROW(g.at({4, 0}), std::out_of_range);
  EXPECT_THROW(g.at({0, -1}), std::out_of_range);
}

TEST(OccupancyMap, CellStatesFollowTheTwoChannels) {
  OccupancyMap m = OccupancyMap::centered(480, 0.1);
  EXPECT_EQ(m.geometry(), kPaperGrid);
  const Cell c{10, 20};
  EXPECT_EQ(m.state(c), CellState::kUnknown);
  m.set(c, CellState::kFree);
  EXPECT_TRUE(m.is_free(c));
  EXPECT_EQ(m.explored()[c], 1);
  EXPECT_EQ(m.occupied()[c], 0);
  m.set(c, CellState::kOccupied);
  EXPECT_TRUE(m.is_occupied(c));
  m.set(c, CellState::kUnknown);
  EXPECT_TRUE(m.is_unknown(c));
  EXPECT_EQ(m.occupied()[c], 0);
}

TEST(OccupancyMap, ExploredAreaCountsFreeAndOccupiedCells) {
  OccupancyMap m = OccupancyMap::centered(480, 0.1);
  for (int x = 0; x < 100; ++x) m.set({x, 0}, x % 2 ? CellState::kFree : CellState::kOccupied);
  EXPECT_EQ(m.explored_cells(), 100u);
  EXPECT_NEAR(m.explored_area_m2(), 1.0, 1e-12);  // 100 cells of 0.01 m²
}

}  // namespace
}  // namespace comap
