#include "comap/mapping/map_image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "comap/core/result.hpp"

namespace comap::mapping {

void write_map_png(const OccupancyMap& map, const std::string& path, const MapDrawing& d) {
  const auto& g = map.geometry();
  const int s = std::max(1, d.pixels_per_cell);
  cv::Mat cells(g.height, g.width, CV_8UC3);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      cv::Vec3b colour;
      switch (map.state({x, y})) {
        case CellState::kUnknown: colour = {205, 205, 205}; break;
        case CellState::kFree: colour = {255, 255, 255}; break;
        case CellState::kOccupied: colour = {40, 40, 40}; break;
      }
      if (d.frontiers && (*d.frontiers)(x, y)) colour = {60, 60, 230};
      cells.at<cv::Vec3b>(g.height - 1 - y, x) = colour;
    }
  cv::Mat img;
  cv::resize(cells, img, cv::Size(), s, s, cv::INTER_NEAREST);

  static const cv::Scalar kColours[] = {{214, 112, 31}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
                                        {75, 86, 140},  {194, 119, 227}, {34, 189, 188}, {207, 190, 23}};
  auto px = [&](Point2 p) {
    return cv::Point(static_cast<int>((p.x - g.origin.x) / g.resolution * s),
                     static_cast<int>((g.height - (p.y - g.origin.y) / g.resolution) * s));
  };
  for (std::size_t i = 0; i < d.robots.size(); ++i) {
    const auto& r = d.robots[i];
    const cv::Scalar colour = kColours[i % std::size(kColours)];
    for (std::size_t k = 1; k < r.trajectory.size(); ++k)
      cv::line(img, px(r.trajectory[k - 1]), px(r.trajectory[k]), colour, std::max(1, s / 2), cv::LINE_AA);
    for (const Point2& goal : r.goals) cv::drawMarker(img, px(goal), colour, cv::MARKER_TILTED_CROSS, 4 * s, std::max(1, s / 2));
    const int radius = std::max(2, static_cast<int>(d.robot_radius_m / g.resolution * s));
    cv::circle(img, px(r.pose.translation()), radius, colour, cv::FILLED, cv::LINE_AA);
    cv::line(img, px(r.pose.translation()), px(r.pose.transform({2 * d.robot_radius_m, 0})), {0, 0, 0},
             std::max(1, s / 2), cv::LINE_AA);
  }
  if (d.crop_to_explored) {
    int x0 = g.width, x1 = -1, y0 = g.height, y1 = -1;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        if (map.explored()(x, y)) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    if (x1 >= 0) {
      constexpr int kMargin = 10;
      x0 = std::max(0, x0 - kMargin), y0 = std::max(0, y0 - kMargin);
      x1 = std::min(g.width - 1, x1 + kMargin), y1 = std::min(g.height - 1, y1 + kMargin);
      // Image rows run north to south.
      img = img(cv::Rect(x0 * s, (g.height - 1 - y1) * s, (x1 - x0 + 1) * s, (y1 - y0 + 1) * s)).clone();
    }
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
  }
  if (!ok) throw Exception(ErrorCode::kIoError, "cannot write map image '" + path + "'");
}

}  // namespace comap::mapping
