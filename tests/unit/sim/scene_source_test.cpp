#include "comap/sim/scene_source.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "comap/core/result.hpp"

namespace comap::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

/// Two 2 x 2 m rooms of the same image, in two folders: `a/room.yaml`, `b/room.yaml`, `a/other.yaml`.
class Maps {
 public:
  Maps() : root_(fs::temp_directory_path() / ("comap_scene_source_test_" + std::to_string(::getpid()))) {
    std::string pgm = "P5\n40 40\n255\n";
    for (int r = 0; r < 40; ++r)
      for (int c = 0; c < 40; ++c) pgm.push_back(static_cast<char>(c == 0 || r == 0 || c == 39 || r == 39 ? 0 : 254));
    for (const char* dir : {"a", "b"}) {
      fs::create_directories(root_ / dir);
      std::ofstream(root_ / dir / "room.pgm", std::ios::binary) << pgm;
    }
    const std::string yaml = "image: room.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
    for (const char* file : {"a/room.yaml", "b/room.yaml", "a/other.yaml"}) std::ofstream(root_ / file) << yaml;
  }
  ~Maps() { fs::remove_all(root_); }
  std::string path(const std::string& rel) const { return (root_ / rel).string(); }

 private:
  fs::path root_;
};

TEST(SceneSource, TwoMapsInOneFolderGetTheirOwnNames) {
  const Maps maps;
  const Config c;
  const std::vector<SceneSource> scenes{resolve_scene(maps.path("a/room.yaml"), c),
                                        resolve_scene(maps.path("a/other.yaml"), c)};
  EXPECT_EQ(scenes[0].name, "room");
  EXPECT_EQ(scenes[1].name, "other");
  EXPECT_NO_THROW(check_unique_scene_names(scenes));
}

TEST(SceneSource, ANameTakenTwiceInARunNamesBothSpecs) {
  const Maps maps;
  const Config c;
  const std::string a = maps.path("a/room.yaml"), b = maps.path("b/room.yaml");
  EXPECT_THAT([&] { check_unique_scene_names({resolve_scene(a, c), resolve_scene(b, c)}); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("scenes '" + a + "' and '" + b + "' are both named 'room'"),
                                             HasSubstr("rename one"))));
  const SceneSource twice = resolve_scene("gibson-small:3", c);
  EXPECT_THAT([&] { check_unique_scene_names({twice, twice}); },
              ThrowsMessage<Exception>(HasSubstr("scene 'gibson-small:3' is given twice")));
  // A preset without a seed is seed 1: the same scene under two specs.
  EXPECT_THAT([&] { check_unique_scene_names({resolve_scene("gibson-small", c), resolve_scene("gibson-small:1", c)}); },
              ThrowsMessage<Exception>(HasSubstr("scenes 'gibson-small' and 'gibson-small:1' are both named")));
}

TEST(SceneSource, AnImageOrOtherFileSaysWhatIsExpected) {
  const Maps maps;
  const Config c;
  const std::string pgm = maps.path("a/room.pgm");
  EXPECT_THAT([&] { resolve_scene(pgm, c); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("scene '" + pgm + "': expected a ROS map_server .yaml file"),
                                             HasSubstr("or a preset NAME[:SEED] (presets: gibson-small,"),
                                             HasSubstr("did you mean '" + maps.path("a/room.yaml") + "'?"))));
  EXPECT_THAT([&] { resolve_scene("floor.png", c); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("scene 'floor.png': expected a ROS map_server .yaml"),
                                             ::testing::Not(HasSubstr("did you mean")))));
  // A word stays a preset name, with the existing message.
  EXPECT_THAT([&] { resolve_scene("gibson-huge", c); },
              ThrowsMessage<Exception>(HasSubstr("unknown scene preset 'gibson-huge' (valid: gibson-small")));
}

TEST(SceneSource, APresetSeedBeyond64BitsIsNamed) {
  const Config c;
  EXPECT_THAT([&] { resolve_scene("gibson-small:99999999999999999999", c); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("scene 'gibson-small:99999999999999999999'"),
                                             HasSubstr("(more than 64 bits)"))));
  EXPECT_EQ(resolve_scene("gibson-small:18446744073709551615", c).name, "gibson-small:18446744073709551615");
}

}  // namespace
}  // namespace comap::sim
