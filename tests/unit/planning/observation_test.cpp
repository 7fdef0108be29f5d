// The learned planner's observation on small hand-made maps: each channel,
// the node sets and their order, the distances and both masks.
#include "comap/planning/observation.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "comap/core/result.hpp"

namespace comap::planning {
namespace {

using ::testing::ElementsAre;

/// The pooled cells where a channel is nonzero, as (x, y) pairs in row-major order.
std::vector<std::pair<int, int>> set_cells(const GridMap<float>& channel) {
  std::vector<std::pair<int, int>> cells;
  for (int y = 0; y < channel.height(); ++y)
    for (int x = 0; x < channel.width(); ++x)
      if (channel(x, y) != 0.0f) cells.emplace_back(x, y);
  return cells;
}

std::vector<std::pair<int, int>> cells_of(const std::vector<ObservationNode>& nodes) {
  std::vector<std::pair<int, int>> cells;
  for (const auto& n : nodes) cells.emplace_back(n.cell.x, n.cell.y);
  return cells;
}

RobotInput robot_at(const GridGeometry& g, Cell c, const char* id = "r0") {
  const Point2 p = g.cell_center(c);
  return {RobotId(id), Pose2(p.x, p.y, 0.0)};
}

// 24 x 24 cells of 10 cm (pooled: 6 x 6). The left half (x < 12) is explored
// free but for one occupied cell at (2, 20); the right half is unknown, so
// the frontier is the column x = 11 (rows 1 to 22). One robot at (5, 5).
struct HalfMap {
  OccupancyMap map{GridGeometry{24, 24, 0.1, {0, 0}}};
  HalfMap() {
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 12; ++x) map.set({x, y}, CellState::kFree);
    map.set({2, 20}, CellState::kOccupied);
  }
  const GridGeometry& g() const { return map.geometry(); }
};

TEST(Observation, ChannelsOnAHandMadeMap) {
  const HalfMap h;
  PlanningInput in = prepare_planning_input(h.map, {robot_at(h.g(), {5, 5})});
  in.past_positions[0] = {h.g().cell_center({1, 1}), h.g().cell_center({4, 4})};  // the second is where it stands now
  in.departed_positions = {h.g().cell_center({9, 13}), h.g().cell_center({5, 6})};  // a robot that left; (5, 6) is under r0 now
  in.past_goals = {h.g().cell_center({10, 20})};
  ObservationExtras extras;
  extras.trajectory = GridMap<std::uint8_t>(h.g(), 0);
  mark_trajectory(extras.trajectory, h.g().cell_center({1, 1}), h.g().cell_center({5, 1}));
  // Ground truth on a grid that starts 4 cells left of the map: its (6, 10) is the map's (2, 10).
  GridMap<std::uint8_t> truth(GridGeometry{8, 24, 0.1, {-0.4, 0.0}}, 0);
  truth(6, 10) = 1;
  truth(1, 3) = 1;  // off the map: left out
  extras.explorable = &truth;

  const Observation ob = make_observation(in, extras);
  EXPECT_EQ(ob.pooled.width, 6);
  EXPECT_EQ(ob.pooled.height, 6);
  EXPECT_DOUBLE_EQ(ob.pooled.resolution, 0.4);
  // (2, 20) dilated by a disc of 2 cells reaches x 0..4, y 18..22, but not
  // (4, 19) or (3, 18) (a 5 x 5 ellipse would): so not the pooled (1, 4).
  EXPECT_THAT(set_cells(ob.obstacle), ElementsAre(std::pair{0, 4}, std::pair{0, 5}, std::pair{1, 5}));
  std::vector<std::pair<int, int>> explored;
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 3; ++x) explored.emplace_back(x, y);
  EXPECT_EQ(set_cells(ob.explored), explored);
  // The frontier column x = 11 is pooled column 2; the robot's own cell (1, 1) joins it.
  EXPECT_THAT(set_cells(ob.frontier), ElementsAre(std::pair{2, 0}, std::pair{1, 1}, std::pair{2, 1}, std::pair{2, 2},
                                                  std::pair{2, 3}, std::pair{2, 4}, std::pair{2, 5}));
  EXPECT_THAT(set_cells(ob.robots), ElementsAre(std::pair{1, 1}));
  EXPECT_THAT(set_cells(ob.trajectory), ElementsAre(std::pair{0, 0}, std::pair{1, 0}));
  EXPECT_THAT(set_cells(ob.explorable), ElementsAre(std::pair{0, 2}));
  // Earlier positions in the robot's current cell are left out; the departed robot's other one stays.
  EXPECT_THAT(set_cells(ob.history_robots), ElementsAre(std::pair{0, 0}, std::pair{2, 3}));
  EXPECT_THAT(set_cells(ob.history_goals), ElementsAre(std::pair{2, 5}));
}

TEST(Observation, NodesInRowMajorOrderWithTheirFeatures) {
  const HalfMap h;
  PlanningInput in = prepare_planning_input(h.map, {robot_at(h.g(), {5, 5})});
  in.past_positions[0] = {h.g().cell_center({1, 1})};
  in.past_goals = {h.g().cell_center({10, 20}), h.g().cell_center({1, 22})};
  const Observation ob = make_observation(in);

  ASSERT_EQ(ob.frontier_count(), 7u);
  EXPECT_EQ(cells_of(ob.frontier_nodes), set_cells(ob.frontier));
  for (const auto& n : ob.frontier_nodes) {
    EXPECT_EQ(n.kind, NodeKind::kFrontier);
    if (n.cell == Cell{1, 1}) {
      EXPECT_EQ(n.frontier, -1) << "the robot's cell holds no frontier node";
      continue;
    }
    ASSERT_GE(n.frontier, 0);
    const Cell c = in.frontiers.nodes[n.frontier].cell;
    EXPECT_EQ((Cell{c.x / 4, c.y / 4}), n.cell);
  }
  const auto& f = ob.frontier_nodes.front();  // pooled (2, 0): row 0, col 2
  EXPECT_THAT(f.features, ElementsAre((0.0f - 60) / 84, (2.0f - 60) / 84, 1.0f, 0.0f));
  ASSERT_EQ(ob.robot_nodes.size(), 1u);
  EXPECT_THAT(ob.robot_nodes[0].features, ElementsAre((1.0f - 60) / 84, (1.0f - 60) / 84, 0.0f, 1.0f));
  EXPECT_THAT(cells_of(ob.history_robot_nodes), ElementsAre(std::pair{0, 0}));
  EXPECT_THAT(ob.history_robot_nodes[0].features[3], 1.0f);
  // Row-major: (0, 5) before (2, 5).
  EXPECT_THAT(cells_of(ob.history_goal_nodes), ElementsAre(std::pair{0, 5}, std::pair{2, 5}));
  EXPECT_THAT(ob.history_goal_nodes[0].features[2], 1.0f);
  // A pooled cell decodes to its cell x 4 + 2.
  EXPECT_EQ(ob.goal_of(h.g(), {2, 1}), h.g().cell_center({10, 6}));
}

TEST(Observation, DistancesInFiveMetreUnitsAtFrontierCellsMinPooled) {
  const HalfMap h;
  const PlanningInput in = prepare_planning_input(h.map, {robot_at(h.g(), {5, 5}, "a"), robot_at(h.g(), {5, 17}, "b")});
  ObservationOptions plain;
  plain.obstacle_resistance = false;
  const Observation ob = make_observation(in, {}, plain);
  ASSERT_EQ(ob.robot_count(), 2u);
  ASSERT_EQ(ob.distance_fields.size(), 2u);
  auto node = [&](Cell c) {
    for (std::size_t f = 0; f < ob.frontier_count(); ++f)
      if (ob.frontier_nodes[f].cell == c) return f;
    ADD_FAILURE() << "no frontier node at " << c.x << ", " << c.y;
    return std::size_t{0};
  };
  // Robot a at (5, 5): the nearest frontier cell of pooled (2, 1) is (11, 5),
  // six cells along an axis (the march is exact there): 0.6 m = 0.12 units.
  EXPECT_NEAR(ob.distance(0, node({2, 1})), 0.12, 1e-4);
  // Its own cell reads 0; robot b's cell (1, 4) is 1.2 m away: 0.24.
  EXPECT_EQ(ob.distance(0, node({1, 1})), 0.0f);
  EXPECT_NEAR(ob.distance(0, node({1, 4})), 0.24, 1e-4);
  // Cells without a frontier read the cap, as do the unknown half's cells.
  EXPECT_EQ(ob.distance_fields[0](0, 0), 4.0f);
  EXPECT_EQ(ob.distance_fields[0](4, 3), 4.0f);
  for (std::size_t r = 0; r < 2; ++r)
    for (std::size_t f = 0; f < ob.frontier_count(); ++f) {
      EXPECT_EQ(ob.distance(r, f), ob.distance_fields[r][ob.frontier_nodes[f].cell]);
      EXPECT_FALSE(ob.unreachable[r * ob.frontier_count() + f]);
      EXPECT_FALSE(ob.outside_window[r * ob.frontier_count() + f]);
    }

  // Eq. 7 divides by epsilon + min(tau, D_o) lambda_o: far from every
  // obstacle (D_o >= tau) that is 1.001.
  const Observation resisted = make_observation(in);
  EXPECT_NEAR(resisted.distance(0, node({2, 1})), 0.12 / 1.001, 1e-5);
}

TEST(Observation, ObstacleResistanceRaisesDistancesNearWalls) {
  HalfMap h;
  // An obstacle seen inside the unknown half, three cells from the frontier cell (11, 5).
  h.map.set({14, 5}, CellState::kOccupied);
  const PlanningInput in = prepare_planning_input(h.map, {robot_at(h.g(), {5, 5})});
  ObservationOptions plain;
  plain.obstacle_resistance = false;
  const Observation a = make_observation(in, {}, plain), b = make_observation(in);
  std::size_t f = 0;
  while (!(a.frontier_nodes[f].cell == Cell{2, 1})) ++f;
  // The node's minimum stays at (11, 5) only if its neighbours, farther from
  // the obstacle and from the robot, do not undercut it; compute both sides.
  const float d_plain = a.distance(0, f);
  ASSERT_GT(d_plain, 0.1f);
  EXPECT_GT(b.distance(0, f), d_plain * 1.1f) << "eq. 7 should raise a distance next to an obstacle";
  // Where no frontier cell of the node is within tau of an obstacle, only the 1.001 remains.
  std::size_t far = 0;
  while (!(a.frontier_nodes[far].cell == Cell{2, 5})) ++far;
  EXPECT_NEAR(b.distance(0, far), a.distance(0, far) / 1.001, 1e-5);
}

// 32 m x 10 m at 10 cm: explored up to x = 300, unknown beyond. A wall at
// x = 20 from the floor to y = 89 (a one-metre gap at the top) hides an
// unknown pocket 1 m behind it; a second pocket lies open on the robot's side.
struct Corridor {
  OccupancyMap map{GridGeometry{320, 100, 0.1, {0, 0}}};
  Corridor() {
    for (int y = 0; y < 100; ++y)
      for (int x = 0; x < 300; ++x) map.set({x, y}, CellState::kFree);
    for (int y = 0; y < 90; ++y) map.set({20, y}, CellState::kOccupied);
    for (int y = 3; y < 7; ++y)
      for (int x = 30; x < 34; ++x) map.set({x, y}, CellState::kUnknown);  // behind the wall
    for (int y = 40; y < 44; ++y)
      for (int x = 8; x < 12; ++x) map.set({x, y}, CellState::kUnknown);   // in the open
  }
};

TEST(Observation, MasksBeyondTenMetresAndOutsideTheWindow) {
  const Corridor c;
  const auto& g = c.map.geometry();
  const PlanningInput in = prepare_planning_input(c.map, {robot_at(g, {5, 5})});
  const Observation ob = make_observation(in);
  const std::size_t n = ob.frontier_count();
  int behind_wall = 0, open = 0, far = 0;
  for (std::size_t f = 0; f < n; ++f) {
    const Cell p = ob.frontier_nodes[f].cell;
    const bool unreachable = ob.unreachable[f], outside = ob.outside_window[f];
    if (p.x >= 74) {  // the unknown end, 29 m away
      ++far;
      EXPECT_TRUE(outside) << p.x << ", " << p.y;
      EXPECT_TRUE(unreachable) << p.x << ", " << p.y;
    } else if (p.x >= 7 && p.x <= 8 && p.y <= 2) {  // behind the wall: 2.5 m away, 17 m to walk
      ++behind_wall;
      EXPECT_FALSE(outside);
      EXPECT_TRUE(unreachable) << "geodesic " << ob.distance(0, f) * 5 << " m";
      EXPECT_GT(ob.distance(0, f), 2.0f);
    } else if (p.x >= 1 && p.x <= 3 && p.y >= 9 && p.y <= 11) {  // the open pocket, about 3.5 m
      ++open;
      EXPECT_FALSE(outside);
      EXPECT_FALSE(unreachable);
      EXPECT_LT(ob.distance(0, f), 1.0f);
    }
  }
  EXPECT_GT(behind_wall, 0);
  EXPECT_GT(open, 0);
  EXPECT_GT(far, 0);

  // A 4 m window (2 m each way, 5 pooled cells) leaves the open pocket outside but reachable.
  ObservationOptions narrow;
  narrow.window_m = 4.0;
  const Observation nw = make_observation(in, {}, narrow);
  for (std::size_t f = 0; f < nw.frontier_count(); ++f) {
    const Cell p = nw.frontier_nodes[f].cell;
    EXPECT_EQ(static_cast<bool>(nw.outside_window[f]), std::abs(p.x - 1) > 5 || std::abs(p.y - 1) > 5);
    if (p.x >= 1 && p.x <= 3 && p.y >= 10) {
      EXPECT_FALSE(nw.unreachable[f]);
    }
  }
}

TEST(Observation, EveryRobotIsAFrontierNodeOnAFullyExploredMap) {
  OccupancyMap map(GridGeometry{40, 40, 0.1, {0, 0}});
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) map.set({x, y}, CellState::kFree);
  const auto& g = map.geometry();
  const PlanningInput in = prepare_planning_input(map, {robot_at(g, {30, 5}, "a"), robot_at(g, {5, 30}, "b")});
  ASSERT_TRUE(in.frontiers.nodes.empty());
  const Observation ob = make_observation(in);
  // Row-major: b's cell (1, 7) comes after a's (7, 1).
  EXPECT_THAT(cells_of(ob.frontier_nodes), ElementsAre(std::pair{7, 1}, std::pair{1, 7}));
  EXPECT_EQ(ob.distance(0, 0), 0.0f);
  EXPECT_EQ(ob.distance(1, 1), 0.0f);
  // a to b: about 3.5 m, 0.71 units, with the 1.001 of eq. 7.
  EXPECT_NEAR(ob.distance(0, 1), std::hypot(2.5, 2.5) / 5 / 1.001, 0.03);
}

TEST(Observation, BadInputIsNamed) {
  const HalfMap h;
  const PlanningInput in = prepare_planning_input(h.map, {robot_at(h.g(), {5, 5})});
  ObservationExtras wrong;
  wrong.trajectory = GridMap<std::uint8_t>(GridGeometry{10, 10, 0.1, {0, 0}}, 0);
  EXPECT_THAT([&] { make_observation(in, wrong); },
              ::testing::ThrowsMessage<Exception>(::testing::HasSubstr("trajectory grid (10 x 10)")));
  GridMap<std::uint8_t> shifted(GridGeometry{24, 24, 0.1, {0.05, 0.0}}, 0);
  ObservationExtras misaligned;
  misaligned.explorable = &shifted;
  EXPECT_THAT([&] { make_observation(in, misaligned); },
              ::testing::ThrowsMessage<Exception>(::testing::HasSubstr("not aligned")));
  ObservationOptions zero;
  zero.pool = 0;
  EXPECT_THAT([&] { make_observation(in, {}, zero); },
              ::testing::ThrowsMessage<Exception>(::testing::HasSubstr("pool must be >= 1, got 0")));
}

TEST(Observation, OptionsFromTheConfig) {
  Config c;
  c.planning.obstacle_resistance = false;
  c.planning.frontier_max_distance_m = 7.5;
  c.planning.fmm_tau = 3.0;
  const auto o = ObservationOptions::from(c);
  EXPECT_FALSE(o.obstacle_resistance);
  EXPECT_FLOAT_EQ(o.reachable_within, 1.5f);
  EXPECT_DOUBLE_EQ(o.tau, 3.0);
}

}  // namespace
}  // namespace comap::planning
