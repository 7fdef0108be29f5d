// Map pictures: the legend band under the map names every robot in its
// colour, with the start, end and goal markers and a scale bar of a round
// length; without it the picture is the map alone.
#include "comap/mapping/map_image.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "comap/core/result.hpp"

namespace comap::mapping {
namespace {

namespace fs = std::filesystem;

OccupancyMap walled_room() {
  OccupancyMap map(GridGeometry{200, 100, 0.1, {0, 0}});  // 20 x 10 m
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 200; ++x)
      map.set({x, y}, x == 0 || y == 0 || x == 199 || y == 99 ? CellState::kOccupied : CellState::kFree);
  return map;
}

MapDrawing two_robots() {
  MapDrawing d;
  d.pixels_per_cell = 2;
  d.robots.push_back({Pose2{5, 5, 0}, {{2, 2}, {5, 5}}, {{8, 8}}, "scout"});
  d.robots.push_back({Pose2{15, 5, 0}, {{18, 2}, {15, 5}}, {{12, 8}}, ""});
  return d;
}

/// Pixels of `img` in rows [y0, y1) within 30 of `bgr` in each channel.
int pixels_like(const cv::Mat& img, int y0, int y1, cv::Vec3b bgr) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      n += std::abs(p[0] - bgr[0]) < 30 && std::abs(p[1] - bgr[1]) < 30 && std::abs(p[2] - bgr[2]) < 30;
    }
  return n;
}

TEST(MapImage, TheLegendBandShowsEveryRobotsColourAndAScaleBar) {
  const fs::path dir = fs::temp_directory_path() / ("comap_map_image_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  MapDrawing d = two_robots();
  write_map_png(walled_room(), (dir / "with.png").string(), d);
  d.legend = false;
  write_map_png(walled_room(), (dir / "without.png").string(), d);
  const cv::Mat with = cv::imread((dir / "with.png").string()), without = cv::imread((dir / "without.png").string());
  fs::remove_all(dir);
  ASSERT_FALSE(with.empty());
  ASSERT_FALSE(without.empty());
  EXPECT_EQ(without.rows, 200);  // 100 cells at 2 pixels
  EXPECT_EQ(without.cols, 400);
  ASSERT_GT(with.rows, without.rows);
  EXPECT_EQ(with.cols, without.cols);
  // Under the map: a swatch of each robot's colour (BGR), and black (bar and text).
  EXPECT_GT(pixels_like(with, without.rows, with.rows, {214, 112, 31}), 50);
  EXPECT_GT(pixels_like(with, without.rows, with.rows, {44, 160, 44}), 50);
  EXPECT_GT(pixels_like(with, without.rows, with.rows, {0, 0, 0}), 100);
  // The map itself is the same picture.
  cv::Mat top = with(cv::Rect(0, 0, without.cols, without.rows));
  EXPECT_EQ(cv::norm(top, without, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace comap::mapping
