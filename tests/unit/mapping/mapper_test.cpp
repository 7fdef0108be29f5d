#include "comap/mapping/mapper.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"
#include "comap/sim/scene_analysis.hpp"
#include "comap/sim/scene_generator.hpp"
#include "mapping_test_util.hpp"

namespace comap::mapping {
namespace {

using testing::render_frame;

const RobotId kA("a"), kB("b");

/// A map of 10 cm cells with the origin on a cell corner: world (0, 0) is a corner.
GridGeometry small_map() { return GridGeometry{120, 120, 0.1, {-6.0, -6.0}}; }

/// A wall segment x in [2.0, 2.1], y in [-1, 1], 2.5 m tall, alone on the floor.
Scene wall_ahead() { return sim::scene_from_boxes("wall", {{2.0, -1.0, 0.0, 2.1, 1.0, 2.5}}); }

TEST(Mapper, WallSeenFromAKnownPoseGivesExactlyItsCells) {
  Mapper m(small_map());
  ASSERT_TRUE(m.add_robot(kA, Pose2(0, 0, 0)).ok());
  const auto report = m.integrate(render_frame(wall_ahead(), kA, Pose2(0, 0, 0)));
  ASSERT_TRUE(report.ok());
  EXPECT_GT(report->points, 3000u);
  const OccupancyMap& s = m.static_map();
  const auto& g = s.geometry();
  // Occupied: exactly the wall's 20 cells (x in [2.0, 2.1), y in [-1, 1)).
  std::size_t occupied = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (!s.is_occupied({x, y})) continue;
      ++occupied;
      const Point2 c = g.cell_center({x, y});
      EXPECT_NEAR(c.x, 2.05, 1e-9) << "occupied cell at " << c.x << ", " << c.y;
      EXPECT_LT(std::abs(c.y), 1.0);
    }
  EXPECT_EQ(occupied, 20u);
  // Free: the floor between the camera and the wall inside the view.
  for (double x = 0.25; x < 1.95; x += 0.1)
    for (double y = -0.45 * x; y <= 0.45 * x; y += 0.1)
      EXPECT_TRUE(s.is_free(g.world_to_cell({x, y}))) << "at " << x << ", " << y;
  // Unknown: behind the wall, outside the view, beyond the 3.2 m range.
  EXPECT_TRUE(s.is_unknown(g.world_to_cell({2.5, 0.0})));
  EXPECT_TRUE(s.is_unknown(g.world_to_cell({-1.0, 0.0})));
  EXPECT_TRUE(s.is_unknown(g.world_to_cell({1.0, 1.5})));   // 56 deg off the axis
  EXPECT_TRUE(s.is_free(g.world_to_cell({2.5, 2.0})));      // past the wall's end, in view and in range
  EXPECT_TRUE(s.is_unknown(g.world_to_cell({3.6, 2.5})));   // in view, past the range
  // The robot's own body is in the fused map, not in the static one.
  EXPECT_TRUE(m.map().is_occupied(g.world_to_cell({0.05, 0.05})));
  EXPECT_FALSE(s.is_occupied(g.world_to_cell({0.05, 0.05})));
}

TEST(Mapper, TableTopAboveTheHeadIsNoObstacleItsLegsAre) {
  // Top at 0.70-0.74 m (above 0.5 + 0.08), legs 5 cm square at its corners.
  const Scene table = sim::scene_from_boxes("table", {{1.5, -0.5, 0.70, 2.5, 0.5, 0.74},
                                                      {1.5, -0.5, 0.0, 1.55, -0.45, 0.70},
                                                      {2.45, -0.5, 0.0, 2.5, -0.45, 0.70},
                                                      {1.5, 0.45, 0.0, 1.55, 0.5, 0.70},
                                                      {2.45, 0.45, 0.0, 2.5, 0.5, 0.70}});
  Mapper m(small_map());
  ASSERT_TRUE(m.add_robot(kA, Pose2(0, 0, 0)).ok());
  ASSERT_TRUE(m.integrate(render_frame(table, kA, Pose2(0, 0, 0))).ok());
  const OccupancyMap& s = m.static_map();
  const auto& g = s.geometry();
  EXPECT_TRUE(s.is_occupied(g.world_to_cell({1.52, -0.48})));
  EXPECT_TRUE(s.is_occupied(g.world_to_cell({1.52, 0.48})));
  // Under the top, between the legs: open floor, seen.
  for (double x = 1.65; x < 2.4; x += 0.1)
    for (double y = -0.3; y <= 0.3; y += 0.1) EXPECT_TRUE(s.is_free(g.world_to_cell({x, y}))) << x << ", " << y;
}

TEST(Mapper, AnotherRobotIsNotAWallAndItsCellsReopenWhenItLeaves) {
  Mapper m(small_map());
  const Pose2 b_pose(1.0, 0.0, 0.0);
  ASSERT_TRUE(m.add_robot(kA, Pose2(0, 0, 0)).ok());
  ASSERT_TRUE(m.add_robot(kB, b_pose).ok());
  ASSERT_TRUE(m.integrate(render_frame(wall_ahead(), kA, Pose2(0, 0, 0), {b_pose.translation()})).ok());
  const auto& g = m.map().geometry();
  const Cell under_b = g.world_to_cell({0.95, 0.05});
  // Seen by A, B's body is not burnt into the map ...
  std::size_t static_occupied_near_b = 0;
  for (double x = 0.7; x <= 1.3; x += 0.1)
    for (double y = -0.3; y <= 0.3; y += 0.1) static_occupied_near_b += m.static_map().is_occupied(g.world_to_cell({x, y}));
  EXPECT_EQ(static_occupied_near_b, 0u);
  // ... but reads occupied in the fused map while B stands there.
  EXPECT_TRUE(m.map().is_occupied(under_b));
  ASSERT_TRUE(m.update_pose(kB, Pose2(-3.0, -3.0, 0.0)).ok());
  EXPECT_TRUE(m.map().is_free(under_b));
  ASSERT_TRUE(m.remove_robot(kB).ok());
  EXPECT_TRUE(m.map().is_free(g.world_to_cell({-2.95, -2.95})));
  EXPECT_FALSE(m.has_robot(kB));
}

TEST(Mapper, FusingTwoRobotsIsTheUnionOfTheirMaps) {
  const Scene scene = sim::generate_scene("gibson-middle", 2);
  const GridGeometry geometry = scene.map_geometry(480);
  Config config;
  sim::FleetSim fleet(scene, config);
  const auto a = fleet.add_robot().value(), b = fleet.add_robot().value();
  Mapper only_a(geometry), only_b(geometry), both(geometry);
  for (Mapper* m : {&only_a, &only_b, &both}) {
    ASSERT_TRUE(m->add_robot(a, fleet.robot(a)->pose).ok());
    ASSERT_TRUE(m->add_robot(b, fleet.robot(b)->pose).ok());
  }
  Rng rng(3);
  for (int t = 0; t < 60; ++t) {
    fleet.step({{a, static_cast<Action>(rng.uniform_int(1, 3))}, {b, static_cast<Action>(rng.uniform_int(1, 3))}});
    std::vector<DepthFrame> frames;
    for (const auto& o : fleet.observe()) frames.push_back(testing::frame_of(o, fleet.camera()));
    // Every mapper learns both poses; each integrates its own frames.
    for (Mapper* m : {&only_a, &only_b})
      for (const auto& f : frames) ASSERT_TRUE(m->update_pose(f.robot, f.pose).ok());
    ASSERT_TRUE(only_a.integrate(frames[0]).ok());
    ASSERT_TRUE(only_b.integrate(frames[1]).ok());
    EXPECT_EQ(both.integrate_all(frames), 2u);
  }
  const auto& ga = only_a.static_map(), &gb = only_b.static_map(), &gu = both.static_map();
  std::size_t from_b_only = 0;
  for (std::size_t i = 0; i < geometry.cell_count(); ++i) {
    ASSERT_EQ(gu.explored().data()[i], ga.explored().data()[i] | gb.explored().data()[i]) << i;
    ASSERT_EQ(gu.occupied().data()[i], ga.occupied().data()[i] | gb.occupied().data()[i]) << i;
    from_b_only += gb.explored().data()[i] && !ga.explored().data()[i];
  }
  EXPECT_GT(from_b_only, 0u);  // the second robot added something
}

TEST(MapperBadInput, MalformedFramesAreRefusedCountedAndLeaveTheMapAlone) {
  Mapper m(small_map());
  ASSERT_TRUE(m.add_robot(kA, Pose2(0, 0, 0)).ok());
  ASSERT_TRUE(m.integrate(render_frame(wall_ahead(), kA, Pose2(0, 0, 0))).ok());
  const OccupancyMap before = m.map();
  DepthFrame good = render_frame(wall_ahead(), kA, Pose2(0.5, 0.3, 0.2));

  DepthFrame short_depth = good;
  short_depth.depth.resize(100);
  EXPECT_EQ(m.integrate(short_depth).error().code, ErrorCode::kInvalidArgument);
  DepthFrame nan_pose = good;
  nan_pose.pose.x = std::nan("");
  EXPECT_FALSE(m.integrate(nan_pose).ok());
  DepthFrame stranger = good;
  stranger.robot = RobotId("stranger");
  EXPECT_EQ(m.integrate(stranger).error().code, ErrorCode::kNotFound);
  DepthFrame zero_focal = good;
  zero_focal.intrinsics.fx = 0;
  EXPECT_FALSE(m.integrate(zero_focal).ok());
  EXPECT_EQ(m.map(), before);

  const auto& r = m.rejections();
  EXPECT_EQ(r.bad_size, 1u);
  EXPECT_EQ(r.bad_pose, 1u);
  EXPECT_EQ(r.unknown_robot, 1u);
  EXPECT_EQ(r.bad_intrinsics, 1u);
  EXPECT_EQ(r.frames_rejected(), 4u);
}

TEST(MapperBadInput, NaNAndNegativePixelsAreSkippedAndCounted) {
  Mapper clean(small_map()), dirty(small_map());
  for (Mapper* m : {&clean, &dirty}) ASSERT_TRUE(m->add_robot(kA, Pose2(0, 0, 0)).ok());
  const DepthFrame good = render_frame(wall_ahead(), kA, Pose2(0, 0, 0));
  DepthFrame bad = good;
  // Spoil one whole column, so no other pixel of it stands in for the lost rays.
  for (int v = 0; v < bad.intrinsics.height; ++v)
    bad.depth[static_cast<std::size_t>(v) * bad.intrinsics.width + 10] = v % 2 ? -1.0f : std::nanf("");
  ASSERT_TRUE(clean.integrate(good).ok());
  const auto report = dirty.integrate(bad);
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(report->bad_pixels, 96u);
  EXPECT_EQ(dirty.rejections().bad_pixels, 96u);
  // Skipping pixels only ever loses information: nothing appears that the clean frame did not show.
  for (std::size_t i = 0; i < clean.map().explored().data().size(); ++i) {
    ASSERT_LE(dirty.map().explored().data()[i], clean.map().explored().data()[i]);
    ASSERT_LE(dirty.map().occupied().data()[i], clean.map().occupied().data()[i]);
  }
}

TEST(MapperBadInput, RobotBookkeepingErrors) {
  Mapper m(small_map());
  ASSERT_TRUE(m.add_robot(kA, Pose2(0, 0, 0)).ok());
  EXPECT_EQ(m.add_robot(kA, Pose2(1, 0, 0)).error().code, ErrorCode::kAlreadyExists);
  EXPECT_EQ(m.remove_robot(kB).error().code, ErrorCode::kNotFound);
  EXPECT_FALSE(m.update_pose(kA, Pose2(std::nan(""), 0, 0)).ok());
  EXPECT_FALSE(m.add_robot(kB, Pose2(0, std::nan(""), 0)).ok());
}

}  // namespace
}  // namespace comap::mapping
