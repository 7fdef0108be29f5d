#include "comap/referee/coverage.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "comap/core/result.hpp"
#include "comap/sim/scene_analysis.hpp"

namespace comap::referee {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

/// A 10 x 10 scene of 0.1 m cells at (0, 0) whose explorable floor is the
/// cells x in [2, 8), y in [3, 7): 24 cells, 0.24 m².
Scene strip_scene() {
  Scene s;
  s.name = "strip";
  s.grid = GridGeometry{10, 10, 0.1, {0.0, 0.0}};
  s.explorable = GridMap<std::uint8_t>(s.grid, 0);
  for (int y = 3; y < 7; ++y)
    for (int x = 2; x < 8; ++x) s.explorable(x, y) = 1;
  s.explorable_area_m2 = 0.24;
  return s;
}

TEST(Coverage, IsZeroOnAnUnexploredMapAndCountsTheGroundTruthFloor) {
  const Scene s = strip_scene();
  const Coverage c = coverage(OccupancyMap(s.grid), s);
  EXPECT_EQ(c.percent, 0.0);
  EXPECT_EQ(c.covered_m2, 0.0);
  EXPECT_EQ(c.explored_m2, 0.0);
  EXPECT_NEAR(c.explorable_m2, 0.24, 1e-12);
}

TEST(Coverage, CountsOnlyExploredCellsOfTheExplorableFloor) {
  const Scene s = strip_scene();
  OccupancyMap m(s.grid);
  // 6 explorable cells (row y = 3) explored free, 2 occupied explorable
  // cells (they are explored too), and 5 explored cells off the floor.
  for (int x = 2; x < 8; ++x) m.set({x, 3}, CellState::kFree);
  m.set({2, 4}, CellState::kOccupied);
  m.set({3, 4}, CellState::kOccupied);
  for (int x = 0; x < 5; ++x) m.set({x, 9}, CellState::kFree);
  const Coverage c = coverage(m, s);
  EXPECT_NEAR(c.covered_m2, 0.08, 1e-12);
  EXPECT_NEAR(c.explored_m2, 0.13, 1e-12);
  EXPECT_NEAR(c.percent, 100.0 * 8 / 24, 1e-9);
}

TEST(Coverage, AlignsAMapWhoseOriginIsWholeCellsAwayAndCountsCellsOutsideItAsUnexplored) {
  const Scene s = strip_scene();
  // The map starts 3 cells to the right of the scene's grid: scene cell x is
  // map cell x - 3, and scene cells x < 3 lie outside the map.
  OccupancyMap m(GridGeometry{20, 20, 0.1, {0.3, 0.0}});
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) m.set({x, y}, CellState::kFree);
  const Coverage c = coverage(m, s);
  EXPECT_NEAR(c.covered_m2, 0.20, 1e-12);  // x in [3, 8) of 4 rows
  EXPECT_NEAR(c.percent, 100.0 * 20 / 24, 1e-9);
}

TEST(Coverage, IsZeroPercentForASceneWithoutExplorableFloor) {
  Scene s = strip_scene();
  s.explorable = GridMap<std::uint8_t>(s.grid, 0);
  OccupancyMap m(s.grid);
  m.set({1, 1}, CellState::kFree);
  EXPECT_EQ(coverage(m, s).percent, 0.0);
}

TEST(Coverage, RefusesAMapNotAlignedWithTheSceneNamingBothGrids) {
  const Scene s = strip_scene();
  EXPECT_THAT([&] { (void)coverage(OccupancyMap(GridGeometry{10, 10, 0.1, {0.05, 0.0}}), s); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("scene 'strip'"), HasSubstr("origin 0.0500, 0.0000"),
                                             HasSubstr("not aligned"))));
  EXPECT_THAT([&] { (void)coverage(OccupancyMap(GridGeometry{10, 10, 0.05, {0.0, 0.0}}), s); },
              ThrowsMessage<Exception>(HasSubstr("0.05 m cells")));
}

// The sim's room: its explorable floor is the inside of the walls.
TEST(Coverage, CountsTheExploredShareOfASimulatedRoom) {
  const Scene room = sim::scene_from_boxes("room", {{-2.1, -2.1, 0, 2.1, -2.0, 2.5},
                                                    {-2.1, 2.0, 0, 2.1, 2.1, 2.5},
                                                    {-2.1, -2.0, 0, -2.0, 2.0, 2.5},
                                                    {2.0, -2.0, 0, 2.1, 2.0, 2.5}});
  OccupancyMap m(room.map_geometry(480));
  EXPECT_NEAR(coverage(m, room).explorable_m2, 16.0, 1e-9);  // the 4 x 4 m room
  // Explore the left half of the room and beyond.
  const auto& g = m.geometry();
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      if (g.cell_center({x, y}).x < 0.0) m.set({x, y}, CellState::kFree);
  const Coverage c = coverage(m, room);
  EXPECT_NEAR(c.percent, 50.0, 1e-9);
  EXPECT_NEAR(c.covered_m2, 8.0, 1e-9);
  EXPECT_GT(c.explored_m2, c.covered_m2);  // explored cells outside the room do not count
}

void expect_same(const Coverage& a, const Coverage& b) {
  EXPECT_EQ(a.explored_m2, b.explored_m2);
  EXPECT_EQ(a.explorable_m2, b.explorable_m2);
  EXPECT_EQ(a.covered_m2, b.covered_m2);
  EXPECT_EQ(a.percent, b.percent);
}

TEST(CoverageMeter, FedTheNewlyExploredCellsGivesCoveragesNumbersToTheBit) {
  const Scene s = strip_scene();
  // A map offset by 3 cells (scene cells x < 3 lie outside it), already
  // partly explored when the meter starts.
  OccupancyMap m(GridGeometry{20, 20, 0.1, {0.3, 0.0}});
  m.set({0, 3}, CellState::kFree);
  m.set({15, 15}, CellState::kFree);
  CoverageMeter meter(m, s);
  expect_same(meter.coverage(), coverage(m, s));
  // Then row by row, each newly explored cell handed to the meter once.
  for (int y = 0; y < 20; ++y) {
    std::vector<Cell> newly;
    for (int x = 0; x < 20; ++x)
      if (!m.explored()[Cell{x, y}]) {
        m.set({x, y}, (x + y) % 3 ? CellState::kFree : CellState::kOccupied);
        newly.push_back({x, y});
      }
    meter.add(newly);
    expect_same(meter.coverage(), coverage(m, s));
  }
  EXPECT_NEAR(meter.coverage().percent, 100.0 * 20 / 24, 1e-9);
}

TEST(CoverageMeter, RefusesAMapNotAlignedWithTheScene) {
  EXPECT_THAT([&] { CoverageMeter(OccupancyMap(GridGeometry{10, 10, 0.1, {0.05, 0.0}}), strip_scene()); },
              ThrowsMessage<Exception>(HasSubstr("not aligned")));
}

}  // namespace
}  // namespace comap::referee
