#include "comap/mapping/map_image.hpp"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "comap/core/result.hpp"

namespace comap::mapping {
namespace {

const cv::Scalar kColours[] = {{214, 112, 31}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
                               {75, 86, 140},  {194, 119, 227}, {34, 189, 188}, {207, 190, 23}};
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTextScale = 0.45;

/// The longest round length (1, 2 or 5 times a power of ten metres) that
/// fits in `max_m`.
double round_length(double max_m) {
  double length = 0.1;
  for (double decade = 0.1; decade < 1e4; decade *= 10)
    for (const double f : {1.0, 2.0, 5.0})
      if (f * decade <= max_m) length = f * decade;
  return length;
}

/// `map` with a white band under it: a scale bar, the markers' meaning and
/// each robot's colour and label, laid out left to right, wrapping.
cv::Mat with_legend(const cv::Mat& map, const MapDrawing& d, double metres_per_pixel) {
  struct Item {
    std::string text;
    cv::Scalar colour;
    int kind;  // 0 robot (disc), 1 start (ring), 2 end (filled disc), 3 goal (cross)
  };
  std::vector<Item> items;
  for (std::size_t i = 0; i < d.robots.size(); ++i)
    items.push_back({d.robots[i].label.empty() ? "robot " + std::to_string(i) : d.robots[i].label,
                     kColours[i % std::size(kColours)], 0});
  if (!d.robots.empty()) {
    const cv::Scalar grey{90, 90, 90};
    items.push_back({"start", grey, 1});
    items.push_back({"end", grey, 2});
    items.push_back({"goal", grey, 3});
  }
  const int row_h = 22, pad = 8, mark = 14;
  // The scale bar takes the first slot: at most a third of the width.
  const double bar_m = round_length(map.cols / 3.0 * metres_per_pixel);
  const int bar_px = static_cast<int>(bar_m / metres_per_pixel + 0.5);
  char bar_text[32];
  std::snprintf(bar_text, sizeof bar_text, bar_m >= 1 ? "%.0f m" : "%.1f m", bar_m);
  int baseline = 0;
  const int bar_w = bar_px + 6 + cv::getTextSize(bar_text, kFont, kTextScale, 1, &baseline).width;
  // Lay the items out: the bar, then each item, wrapping at the image width.
  std::vector<cv::Point> at;
  int x = pad + bar_w + 2 * pad, rows = 1;
  const int width = std::max(map.cols, pad + bar_w + pad);
  for (const Item& it : items) {
    const int w = mark + 6 + cv::getTextSize(it.text, kFont, kTextScale, 1, &baseline).width + 2 * pad;
    if (x + w > width && x > pad) x = pad, ++rows;
    at.push_back({x, (rows - 1) * row_h});
    x += w;
  }
  cv::Mat out(map.rows + rows * row_h + pad, width, CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(out(cv::Rect(0, 0, map.cols, map.rows)));
  const int top = map.rows + pad / 2;
  const int mid = top + row_h / 2;
  cv::line(out, {pad, mid}, {pad + bar_px, mid}, {0, 0, 0}, 2);
  cv::line(out, {pad, mid - 4}, {pad, mid + 4}, {0, 0, 0}, 2);
  cv::line(out, {pad + bar_px, mid - 4}, {pad + bar_px, mid + 4}, {0, 0, 0}, 2);
  cv::putText(out, bar_text, {pad + bar_px + 6, mid + 5}, kFont, kTextScale, {0, 0, 0}, 1, cv::LINE_AA);
  for (std::size_t i = 0; i < items.size(); ++i) {
    const Item& it = items[i];
    const cv::Point c{at[i].x + mark / 2, top + at[i].y + row_h / 2};
    switch (it.kind) {
      case 0: cv::rectangle(out, {c.x - mark / 2, c.y - 5}, {c.x + mark / 2, c.y + 5}, it.colour, cv::FILLED); break;
      case 1: cv::circle(out, c, 5, it.colour, 1, cv::LINE_AA); break;
      case 2: cv::circle(out, c, 5, it.colour, cv::FILLED, cv::LINE_AA); break;
      default: cv::drawMarker(out, c, it.colour, cv::MARKER_TILTED_CROSS, 10, 1); break;
    }
    cv::putText(out, it.text, {at[i].x + mark + 6, c.y + 5}, kFont, kTextScale, {0, 0, 0}, 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace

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
    if (!r.trajectory.empty()) cv::circle(img, px(r.trajectory.front()), radius, colour, std::max(1, s / 2), cv::LINE_AA);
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
  if (d.legend) img = with_legend(img, d, g.resolution / s);
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
  }
  if (!ok) throw Exception(ErrorCode::kIoError, "cannot write map image '" + path + "'");
}

}  // namespace comap::mapping
