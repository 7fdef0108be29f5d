#include "comap/sim/scene_generator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "comap/core/result.hpp"

#include "comap/sim/scene_analysis.hpp"

namespace comap::sim {
namespace {

struct Case {
  std::string preset;
  int seeds;
};

class ScenePresets : public ::testing::TestWithParam<Case> {};

TEST_P(ScenePresets, LandInTheirAreaBinFitTheMapAndAreConnected) {
  const auto& preset = find_scene_preset(GetParam().preset);
  const RobotConfig robot;
  const MappingConfig mapping;
  for (int seed = 0; seed < GetParam().seeds; ++seed) {
    SCOPED_TRACE(preset.name + ":" + std::to_string(seed));
    const Scene s = generate_scene(preset.name, seed);
    EXPECT_GE(s.explorable_area_m2, preset.min_area_m2);
    EXPECT_LT(s.explorable_area_m2, preset.max_area_m2);
    EXPECT_LE(s.grid.width, 480);
    EXPECT_LE(s.grid.height, 480);
    // The map centred on the scene covers every box. It is the paper's
    // 480 x 480 when it fits the scene, as every procedural scene's does.
    const GridGeometry map = s.map_geometry(0);
    EXPECT_EQ(map, s.map_geometry(480));
    for (const Box& b : s.boxes) {
      EXPECT_TRUE(map.contains(map.world_to_cell({b.min_x + 1e-6, b.min_y + 1e-6})));
      EXPECT_TRUE(map.contains(map.world_to_cell({b.max_x - 1e-6, b.max_y - 1e-6})));
    }
    // Connected: nearly all of the building's open floor is reachable
    // (through doors the body fits through) or seen from where a robot can
    // drive. A room behind a door too narrow for the body would be missing.
    const auto obstacles = rasterize(s.boxes, s.grid, mapping.floor_offset_m, robot.height_m + mapping.head_offset_m);
    const auto walls = rasterize(s.boxes, s.grid, 0.0, 1e9);
    // Open floor inside the outer walls: flood the outside from the grid's border, count the rest.
    GridMap<std::uint8_t> border(s.grid, 0);
    for (int x = 0; x < s.grid.width; ++x) border(x, 0) = 1;
    const auto outside = grow_through_free(border, walls, 1e9);
    std::size_t inside_open = 0;
    for (std::size_t i = 0; i < s.grid.cell_count(); ++i)
      inside_open += !outside.data()[i] && !obstacles.data()[i] && !walls.data()[i];
    const double reached = count_nonzero(s.explorable) / static_cast<double>(inside_open);
    EXPECT_GT(reached, 0.9) << "explorable " << count_nonzero(s.explorable) << " of " << inside_open << " open cells";
    EXPECT_GT(count_nonzero(s.spawn_region), 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(AllPresets, ScenePresets,
                         ::testing::Values(Case{"gibson-small", 30}, Case{"gibson-middle", 25},
                                           Case{"gibson-large", 20}, Case{"mp3d-small", 20},
                                           Case{"mp3d-middle", 12}, Case{"mp3d-large", 6}),
                         [](const auto& info) {
                           std::string n = info.param.preset;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(SceneGenerator, SameSeedSameSceneOtherSeedOtherScene) {
  const Scene a = generate_scene("gibson-middle", 5), b = generate_scene("gibson-middle", 5);
  const Scene c = generate_scene("gibson-middle", 6);
  EXPECT_EQ(a.boxes, b.boxes);
  EXPECT_EQ(a.explorable, b.explorable);
  EXPECT_NE(a.boxes, c.boxes);
  EXPECT_EQ(a.name, "gibson-middle:5");
}

TEST(SceneGenerator, HasFurnitureOfDifferentHeightsAndOverhangingTables) {
  bool tall = false, low = false, table_top = false;
  for (int seed = 0; seed < 5; ++seed)
    for (const Box& b : generate_scene("gibson-large", seed).boxes) {
      tall |= b.min_z == 0.0 && b.max_z > 1.5 && b.max_z < 2.2;  // shelves (walls are >= 2.2)
      low |= b.min_z == 0.0 && b.max_z < 1.0;
      table_top |= b.min_z >= 0.7 && b.max_z < 0.85;
    }
  EXPECT_TRUE(tall);
  EXPECT_TRUE(low);
  EXPECT_TRUE(table_top);
}

TEST(SceneGenerator, UnknownPresetListsTheValidOnes) {
  try {
    generate_scene("gibson-huge", 1);
    FAIL();
  } catch (const Exception& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("unknown scene preset 'gibson-huge'"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("mp3d-large"));
  }
}

TEST(SceneFromBoxes, RejectsEmptyAndInvertedBoxes) {
  EXPECT_THROW(scene_from_boxes("empty", {}), Exception);
  EXPECT_THROW(scene_from_boxes("bad", {Box{0, 0, 0, -1, 1, 1}}), Exception);
}

}  // namespace
}  // namespace comap::sim
