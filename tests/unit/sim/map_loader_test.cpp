#include "comap/sim/map_loader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "comap/core/result.hpp"

#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>

#include "comap/sim/scene_analysis.hpp"
#include "comap/sim/scene_source.hpp"

namespace comap::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

const std::string kShared = COMAP_SHARED_DIR;

/// Free pixels of a binary PGM (P5, 8-bit), read without OpenCV, as map_server classifies them.
std::size_t free_pixels(const std::string& pgm, double free_thresh) {
  std::ifstream in(pgm, std::ios::binary);
  std::string magic;
  in >> magic;
  auto next_int = [&] {
    in >> std::ws;
    while (in.peek() == '#') {
      std::string line;
      std::getline(in, line);
      in >> std::ws;
    }
    int v;
    in >> v;
    return v;
  };
  const int w = next_int(), h = next_int();
  next_int();
  in.get();
  std::vector<unsigned char> px(static_cast<std::size_t>(w) * h);
  in.read(reinterpret_cast<char*>(px.data()), static_cast<std::streamsize>(px.size()));
  std::size_t n = 0;
  for (unsigned char v : px) n += (255.0 - v) / 255.0 < free_thresh;
  return n;
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("comap_map_test_" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string write(const std::string& name, const std::string& content) const {
    std::ofstream(path_ / name, std::ios::binary) << content;
    return (path_ / name).string();
  }
  std::string pgm(const std::string& name, int w, int h, const std::function<unsigned char(int, int)>& value) const {
    std::string data = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) data.push_back(static_cast<char>(value(c, r)));
    return write(name, data);
  }

 private:
  fs::path path_;
};

std::string error_of(const std::string& yaml_path, const MapLoadOptions& options = {}) {
  try {
    load_ros_map(yaml_path, {}, {}, options);
  } catch (const Exception& e) {
    return e.what();
  }
  return "";
}

TEST(MapLoader, RealMapsKeepTheirFreeAreaWithinTwoPercent) {
  if (!fs::exists(kShared + "/scenes/real")) GTEST_SKIP() << "../shared/scenes/real is absent";
  for (const std::string name : {"bookstore", "small-house"}) {
    SCOPED_TRACE(name);
    const std::string dir = kShared + "/scenes/real/" + name;
    const Scene s = load_ros_map(dir + "/map.yaml");
    const double image_free_m2 = free_pixels(dir + "/map.pgm", 0.196) * 0.05 * 0.05;
    const auto solid = rasterize(s.boxes, s.grid, 0.0, 1e9);
    const double scene_free_m2 = (s.grid.cell_count() - count_nonzero(solid)) * s.grid.cell_area();
    EXPECT_NEAR(scene_free_m2, image_free_m2, 0.02 * image_free_m2);
    EXPECT_LE(s.grid.width, 480);
    EXPECT_EQ(s.name, name);
    // Most of the free space is one explorable building.
    EXPECT_GT(s.explorable_area_m2, 0.85 * image_free_m2);
    EXPECT_LE(s.explorable_area_m2, scene_free_m2 + 1e-9);
  }
}

TEST(MapLoader, SyntheticRoomBecomesWallsAroundFreeFloor) {
  TempDir tmp;
  // 80 x 60 pixels of 5 cm: a free 3 x 2 m room inside a one-pixel wall, unknown (205) outside.
  tmp.pgm("room.pgm", 80, 60, [](int c, int r) -> unsigned char {
    if (c < 10 || c >= 70 || r < 10 || r >= 50) return 205;
    if (c == 10 || c == 69 || r == 10 || r == 49) return 0;
    return 254;
  });
  const std::string yaml = tmp.write("room.yaml", "image: room.pgm\nresolution: 0.05\norigin: [-2.0, -1.5, 0.0]\n"
                                                  "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  const Scene s = load_ros_map(yaml);
  const auto solid = rasterize(s.boxes, s.grid, 0.0, 1e9);
  // 58 x 38 free pixels = 5.51 m². Its walls fall mid-cell, so resampling may
  // move each by at most half a cell: at most half a cell times the perimeter.
  const double free_m2 = (s.grid.cell_count() - count_nonzero(solid)) * s.grid.cell_area();
  EXPECT_NEAR(free_m2, 58 * 38 * 0.0025, 0.5 * 0.1 * 2 * (2.9 + 1.9) + 1e-9);
  for (const Box& b : s.boxes) EXPECT_DOUBLE_EQ(b.max_z, 2.5);
  // The room's centre (world (0, 0)) is free and spawnable.
  EXPECT_TRUE(s.spawn_region[s.grid.world_to_cell({0.0, 0.0})]);
  EXPECT_NEAR(s.explorable_area_m2, free_m2, 0.05);
}

TEST(MapLoader, BadInputNamesTheFileAndTheField) {
  TempDir tmp;
  tmp.pgm("ok.pgm", 20, 20, [](int, int) { return 254; });
  tmp.write("corrupt.pgm", "P5\nthis is not an image");
  EXPECT_THAT(error_of("/nonexistent/map.yaml"), AllOf(HasSubstr("'/nonexistent/map.yaml'"), HasSubstr("no such file")));
  EXPECT_THAT(error_of(tmp.write("a.yaml", "image: ok.pgm\norigin: [0, 0, 0]\n")), HasSubstr("missing field 'resolution'"));
  EXPECT_THAT(error_of(tmp.write("b.yaml", "image: ok.pgm\nresolution: -0.05\norigin: [0, 0, 0]\n")),
              HasSubstr("'resolution' must be > 0, got -0.05"));
  EXPECT_THAT(error_of(tmp.write("c.yaml", "image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")),
              AllOf(HasSubstr("c.yaml"), HasSubstr("gone.pgm"), HasSubstr("does not exist")));
  EXPECT_THAT(error_of(tmp.write("d.yaml", "image: corrupt.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")),
              AllOf(HasSubstr("corrupt.pgm"), HasSubstr("not a readable")));
  EXPECT_THAT(error_of(tmp.write("e.yaml", "resolution: 0.05\norigin: [0, 0, 0]\n")), HasSubstr("missing field 'image'"));
  EXPECT_THAT(error_of(tmp.write("f.yaml", "image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: weird\n")),
              HasSubstr("'mode' must be trinary, scale or raw"));
  EXPECT_THAT(error_of(tmp.write("g.yaml", "image: ok.pgm\nresolution: 0.05\norigin: oops\n")),
              HasSubstr("'origin' must be [x, y, yaw]"));
  EXPECT_THAT(error_of(tmp.write("h.yaml", "image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.9\n")),
              HasSubstr("free_thresh < occupied_thresh"));
  EXPECT_THAT(error_of(tmp.write("i.yaml", "image: [unclosed\n")), HasSubstr("invalid YAML"));
}

TEST(MapLoader, NegateOtherThanZeroOrOneIsRefused) {
  TempDir tmp;
  tmp.pgm("ok.pgm", 20, 20, [](int, int) { return 254; });
  EXPECT_THAT(error_of(tmp.write("n.yaml", "image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\n")),
              AllOf(HasSubstr("n.yaml"), HasSubstr("field 'negate' must be 0 or 1, got 2")));
  EXPECT_THAT(error_of(tmp.write("m.yaml", "image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0.5\n")),
              HasSubstr("field 'negate' must be 0 or 1, got 0.5"));
}

TEST(MapLoader, AHugeImageHeaderIsRefusedWithTheFileAndItsSizeBeforeDecoding) {
  TempDir tmp;
  // A header for 10^10 pixels and no pixels: OpenCV would assert without naming the file.
  const std::string pgm = tmp.write("huge.pgm", "P5\n100000 100000\n255\n");
  const std::string yaml = tmp.write("huge.yaml", "image: huge.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
  EXPECT_THAT(error_of(yaml), AllOf(HasSubstr("map '" + yaml + "'"), HasSubstr("image '" + pgm + "'"),
                                    HasSubstr("(100000 x 100000 pixels, 21 bytes)"),
                                    HasSubstr("more than the 100000000 pixels the loader reads")));
  // A PNG says its size in its IHDR chunk.
  std::string png("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\x01\x86\xa0\0\x01\x86\xa0\x08\0\0\0\0", 29);
  tmp.write("huge.png", png);
  EXPECT_THAT(error_of(tmp.write("png.yaml", "image: huge.png\nresolution: 0.05\norigin: [0, 0, 0]\n")),
              AllOf(HasSubstr("huge.png"), HasSubstr("(100000 x 100000 pixels, 29 bytes)")));
}

TEST(MapLoader, ATruncatedImageIsRefusedWithItsSize) {
  TempDir tmp;
  std::string pgm = "P5\n# a comment\n40 30\n255\n";
  pgm += std::string(100, '\xfe');  // 100 of 1200 pixels
  tmp.write("short.pgm", pgm);
  EXPECT_THAT(error_of(tmp.write("s.yaml", "image: short.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")),
              AllOf(HasSubstr("short.pgm"), HasSubstr("(40 x 30 pixels, 125 bytes) is truncated"),
                    HasSubstr("promises 1200 bytes")));
}

TEST(MapLoader, AMapIsNamedAfterItsFileAndMapYamlAfterItsFolder) {
  TempDir tmp;
  tmp.pgm("room.pgm", 40, 40, [](int c, int r) -> unsigned char {
    return c == 0 || r == 0 || c == 39 || r == 39 ? 0 : 254;
  });
  const std::string yaml = "image: room.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  // Two files in one folder used to take the folder's name, both of them.
  EXPECT_EQ(load_ros_map(tmp.write("first.yaml", yaml)).name, "first");
  EXPECT_EQ(load_ros_map(tmp.write("second.yaml", yaml)).name, "second");
  const std::string map_yaml = tmp.write("map.yaml", yaml);
  EXPECT_EQ(load_ros_map(map_yaml).name, fs::path(map_yaml).parent_path().filename().string());
  EXPECT_EQ(scene_name_of_map("/maps/willow/map.yaml"), "willow");
  EXPECT_EQ(scene_name_of_map("/maps/willow/./map.yaml"), "willow");
  EXPECT_EQ(scene_name_of_map("/maps/willow/floor2.yml"), "floor2");
}

/// A free floor of w x h pixels inside a one-pixel wall.
std::string walled_floor(const TempDir& tmp, const std::string& stem, int w, int h, double resolution) {
  tmp.pgm(stem + ".pgm", w, h, [w, h](int c, int r) -> unsigned char {
    return (c == 0 || r == 0 || c == w - 1 || r == h - 1) ? 0 : 254;
  });
  return tmp.write(stem + ".yaml", "image: " + stem + ".pgm\nresolution: " + format_number(resolution) +
                                       "\norigin: [0, 0, 0]\n");
}

TEST(MapLoader, ALargeMapGetsAMapOfItsOwnExtent) {
  TempDir tmp;
  // 1100 x 1200 pixels of 5 cm: 55 x 60 m of free floor, more than the paper's 48 m map.
  const Scene s = load_ros_map(walled_floor(tmp, "big", 1100, 1200, 0.05));
  EXPECT_GT(s.grid.width, 550);
  EXPECT_LE(s.grid.width, 565);
  EXPECT_GT(s.grid.height, 600);
  EXPECT_LE(s.grid.height, 615);
  const GridGeometry map = s.map_geometry(0);
  EXPECT_EQ(map.width, s.grid.width);  // not square: the map follows the scene
  EXPECT_EQ(map.height, s.grid.height);
  EXPECT_EQ(map.origin, s.grid.origin);
  EXPECT_NEAR(s.explorable_area_m2, 55.0 * 60.0, 0.03 * 55.0 * 60.0);
}

TEST(MapLoader, AMapSizeThatIsSetRefusesLargerMapsUnlessCropped) {
  TempDir tmp;
  const std::string yaml = walled_floor(tmp, "big", 1100, 1200, 0.05);
  MapLoadOptions options;
  options.size_cells = 480;
  EXPECT_THAT(error_of(yaml, options),
              AllOf(HasSubstr("big.yaml"), HasSubstr("spans 55.1 x 60.1 m"),
                    HasSubstr("more than the 47 m a map of map.size_cells = 480 holds"), HasSubstr("--crop")));
  options.crop = true;
  const Scene cropped = load_ros_map(yaml, {}, {}, options);
  EXPECT_EQ(cropped.grid.width, 480);
  EXPECT_EQ(cropped.grid.height, 480);
  options.size_cells = 580;  // holds the width, not the height
  const Scene taller = load_ros_map(yaml, {}, {}, options);
  EXPECT_EQ(taller.grid.width, load_ros_map(yaml).grid.width);
  EXPECT_EQ(taller.grid.height, 580);
  EXPECT_EQ(taller.map_geometry(580).width, 580);
}

TEST(MapLoader, CropWithoutAMapSizeKeepsThePapersMap) {
  // What comap-scene --crop has always done, and eval, demo and up --crop do.
  TempDir tmp;
  const std::string yaml = walled_floor(tmp, "big", 1100, 1200, 0.05);
  MapLoadOptions crop;
  crop.crop = true;
  const Scene s = load_ros_map(yaml, {}, {}, crop);
  EXPECT_EQ(s.grid.width, 480);
  EXPECT_EQ(s.grid.height, 480);
  EXPECT_EQ(s.map_geometry(0).width, 480);
  Config config;
  config.map.crop = true;
  EXPECT_EQ(resolve_scene(yaml, config).build().grid, s.grid);
}

TEST(MapLoader, MapsBeyondTheLargestAreRefusedWithTheLimit) {
  TempDir tmp;
  // 2100 x 40 pixels of 10 cm: 210 m long.
  const std::string yaml = walled_floor(tmp, "long", 2100, 40, 0.1);
  EXPECT_THAT(error_of(yaml), AllOf(HasSubstr("long.yaml"), HasSubstr("spans 210 x 4 m"),
                                    HasSubstr("more than the 203.8 m the largest map (2048 cells a side) holds"),
                                    HasSubstr("--crop")));
  MapLoadOptions crop;
  crop.crop = true;
  EXPECT_EQ(load_ros_map(yaml, {}, {}, crop).grid.width, 480);
}

TEST(SceneMap, FitsTheSceneOrRefusesWithBothSizes) {
  Scene s;
  s.name = "wide";
  s.grid = GridGeometry{600, 300, 0.1, {-3.0, 1.0}};
  const GridGeometry fit = s.map_geometry(0);
  EXPECT_EQ(fit.width, 600);
  EXPECT_EQ(fit.height, 480);  // never smaller than the paper's map
  EXPECT_DOUBLE_EQ(fit.origin.x, -3.0);
  EXPECT_NEAR(fit.origin.y, 1.0 - 90 * 0.1, 1e-12);  // centred, whole cells
  EXPECT_EQ(s.map_geometry(700).width, 700);
  EXPECT_EQ(s.map_geometry(700).height, 700);
  auto error_of_size = [&](int size_cells) -> std::string {
    try {
      s.map_geometry(size_cells);
    } catch (const Exception& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_THAT(error_of_size(480), AllOf(HasSubstr("scene 'wide' spans 600 x 300 cells (60 x 30 m)"),
                                        HasSubstr("more than the 480 x 480 map of map.size_cells = 480"),
                                        HasSubstr("map.size_cells to 0")));
  s.grid.width = 2100;
  EXPECT_THAT(error_of_size(0), HasSubstr("more than the largest map (2048 cells a side)"));
}

}  // namespace
}  // namespace comap::sim
