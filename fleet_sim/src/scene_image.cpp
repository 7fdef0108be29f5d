#include "comap/sim/scene_image.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "comap/core/result.hpp"

namespace comap::sim {
namespace {

void write_png(const cv::Mat& img, const std::string& path) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw Exception(ErrorCode::kIoError, "cannot write image '" + path + "'");
}

}  // namespace

void write_scene_png(const Scene& scene, const std::string& path, const std::vector<Pose2>& robots,
                     double robot_radius_m, int ppc) {
  const auto& g = scene.grid;
  cv::Mat img(g.height * ppc, g.width * ppc, CV_8UC3, cv::Scalar(255, 255, 255));
  auto to_px = [&](Point2 p) {
    return cv::Point2d((p.x - g.origin.x) / g.resolution * ppc, (g.height - (p.y - g.origin.y) / g.resolution) * ppc);
  };
  if (scene.explorable.geometry() == g)
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        if (scene.explorable(x, y))
          cv::rectangle(img, cv::Rect(x * ppc, (g.height - 1 - y) * ppc, ppc, ppc), cv::Scalar(235, 225, 200), cv::FILLED);
  // Low boxes first, so that tall ones (walls) stay visible on top.
  std::vector<const Box*> order;
  for (const Box& b : scene.boxes) order.push_back(&b);
  std::stable_sort(order.begin(), order.end(), [](const Box* a, const Box* b) { return a->max_z < b->max_z; });
  for (const Box* b : order) {
    const int shade = static_cast<int>(std::clamp(200.0 - 60.0 * b->max_z, 20.0, 200.0));
    const cv::Point2d p0 = to_px({b->min_x, b->max_y}), p1 = to_px({b->max_x, b->min_y});
    const cv::Scalar colour = b->min_z > 0.3 ? cv::Scalar(120, 170, 120) : cv::Scalar(shade, shade, shade);
    if (b->min_z > 0.3)  // a table top: outline only, the floor under it is open
      cv::rectangle(img, cv::Rect(p0, p1), colour, 1);
    else
      cv::rectangle(img, cv::Rect(p0, p1), colour, cv::FILLED);
  }
  for (const Pose2& r : robots) {
    const cv::Point2d c = to_px(r.translation());
    const double rad = robot_radius_m / g.resolution * ppc;
    cv::circle(img, c, static_cast<int>(std::lround(rad)), cv::Scalar(40, 40, 220), cv::FILLED, cv::LINE_AA);
    const cv::Point2d tip = to_px(r.transform({robot_radius_m * 1.6, 0.0}));
    cv::line(img, c, tip, cv::Scalar(0, 0, 120), std::max(1, ppc / 2), cv::LINE_AA);
  }
  write_png(img, path);
}

void write_depth_png(const DepthImage& depth, const CameraModel& camera, const std::string& path) {
  cv::Mat img(camera.height, camera.width, CV_8UC1);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const float d = depth[static_cast<std::size_t>(v) * camera.width + u];
      img.at<std::uint8_t>(v, u) =
          d <= 0 ? 0 : static_cast<std::uint8_t>(std::clamp(255.0 * (1.0 - d / camera.max_range_m), 1.0, 255.0));
    }
  write_png(img, path);
}

}  // namespace comap::sim
