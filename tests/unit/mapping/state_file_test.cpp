#include "comap/mapping/state_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "comap/mapping/mapper.hpp"
#include "comap/sim/scene_generator.hpp"
#include "mapping_test_util.hpp"

namespace comap::mapping {
namespace {

namespace fs = std::filesystem;

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("comap-state-" + std::to_string(getpid()) + "-" + name)).string();
}

/// A mapper saved mid-run and restored into a new one maps the rest of the
/// run exactly as the one that never stopped.
TEST(MapperState, ARestoredMapperContinuesExactlyAsTheOneThatStopped) {
  const Scene scene = sim::generate_scene("gibson-large", 2);
  const GridGeometry geometry = scene.map_geometry(480);
  Mapper original(geometry);
  testing::RandomWalk walk(scene, original, 9);
  for (int t = 0; t < 60; ++t) original.integrate_all(walk.step());

  const std::string path = temp_path("restore");
  MapperState saved{3, 59, 60, original.static_map(), original.robots()};
  ASSERT_TRUE(save_state(path, saved).ok());
  const auto loaded = load_state(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->episode, 3u);
  EXPECT_EQ(loaded->step, 59);
  EXPECT_EQ(loaded->version, 60u);
  EXPECT_EQ(loaded->robots, original.robots());
  Mapper restored(geometry);
  ASSERT_TRUE(restored.restore(loaded->static_map, loaded->robots).ok());
  EXPECT_EQ(restored.map(), original.map());

  for (int t = 60; t < 160; ++t) {
    const auto frames = walk.step();
    original.integrate_all(frames);
    restored.integrate_all(frames);
  }
  EXPECT_EQ(restored.map(), original.map());
  EXPECT_EQ(restored.static_map(), original.static_map());
  fs::remove(path);
}

TEST(MapperState, RestoringIsRefusedOnAMapperWithRobotsOrAnotherGeometry) {
  const GridGeometry g{100, 100, 0.1, {-5.0, -5.0}};
  Mapper busy(g);
  ASSERT_TRUE(busy.add_robot(RobotId("a"), Pose2(0, 0, 0)).ok());
  EXPECT_FALSE(busy.restore(OccupancyMap(g), {}).ok());
  Mapper fresh(g);
  EXPECT_FALSE(fresh.restore(OccupancyMap(GridGeometry{100, 100, 0.05, {-5.0, -5.0}}), {}).ok());
}

TEST(MapperState, BrokenFilesAreNamedWithWhatIsWrong) {
  const GridGeometry g{64, 48, 0.1, {-3.0, -2.0}};
  OccupancyMap map(g);
  map.set({3, 4}, CellState::kOccupied);
  map.set({5, 4}, CellState::kFree);
  const std::string path = temp_path("broken");
  ASSERT_TRUE(save_state(path, {1, 10, 11, map, {{RobotId("robot 0"), Pose2(1.5, -0.25, 0.5)}}}).ok());
  {
    auto ok = load_state(path);
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_EQ(ok->static_map, map);
    EXPECT_EQ(ok->robots.at(RobotId("robot 0")).y, -0.25);  // ids may hold spaces
  }
  std::ifstream in(path, std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  auto expect_refused = [&](const std::string& content, const std::string& what) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
    const auto r = load_state(path);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
  };
  expect_refused("", "empty");
  expect_refused("hello world\n", "not a comap mapping state");
  expect_refused("comap-mapping-state 7 1 2 3\n", "format 7");
  expect_refused(good.substr(0, good.size() - 3), "cut short");
  expect_refused(good + "x", "bytes after the map");
  std::string nan_pose = good;
  nan_pose.replace(nan_pose.find("1.5"), 3, "nan");
  expect_refused(nan_pose, "");
  EXPECT_EQ(load_state(path + ".missing").error().code, ErrorCode::kNotFound);
  fs::remove(path);
}

}  // namespace
}  // namespace comap::mapping
