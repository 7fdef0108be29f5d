#include "comap/mapping/frontiers.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "comap/core/result.hpp"

namespace comap::mapping {

Frontiers extract_frontiers(const OccupancyMap& map, const MappingConfig& config) {
  const auto& g = map.geometry();
  const int w = g.width, h = g.height;
  const std::uint8_t* explored = map.explored().data().data();
  const std::uint8_t* occupied = map.occupied().data().data();

  // Cells within the clearance of an obstacle: the occupied channel dilated by a disc.
  const cv::Mat occ(h, w, CV_8UC1, const_cast<std::uint8_t*>(occupied));
  const int r = static_cast<int>(std::floor(config.frontier_clearance_m / g.resolution + 1e-9));
  cv::Mat near_obstacle;
  if (r > 0)
    cv::dilate(occ, near_obstacle, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  else
    near_obstacle = occ.clone();

  Frontiers out;
  out.cells = GridMap<std::uint8_t>(g, 0);
  std::uint8_t* f = out.cells.data().data();
  std::vector<std::size_t> found;  // frontier cells in row-major order
  for (int y = 1; y < h - 1; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * w;
    const std::uint8_t* near = near_obstacle.ptr<std::uint8_t>(y);
    for (int x = 1; x < w - 1; ++x) {
      const std::size_t i = row + x;
      if (!explored[i] || occupied[i] || near[x]) continue;
      if (!explored[i - 1] || !explored[i + 1] || !explored[i - w] || !explored[i + w]) {
        f[i] = 1;
        found.push_back(i);
      }
    }
  }

  // Labels are written straight into the result's buffer (OpenCV reuses a
  // matrix of the right size and type).
  out.labels = GridMap<int>(g, 0);
  cv::Mat labels(h, w, CV_32S, out.labels.data().data()), stats, centroids;
  const cv::Mat fm(h, w, CV_8UC1, f);
  const int n = cv::connectedComponentsWithStats(fm, labels, stats, centroids, 8, CV_32S);
  for (int k = 1; k < n; ++k) {
    const double cx = centroids.at<double>(k, 0), cy = centroids.at<double>(k, 1);
    out.clusters.push_back({k - 1, stats.at<int>(k, cv::CC_STAT_AREA),
                            {g.origin.x + (cx + 0.5) * g.resolution, g.origin.y + (cy + 0.5) * g.resolution}});
  }

  // One node per pooled block holding frontier cells, labelled by the block's
  // first frontier cell in row-major order.
  const int b = std::max(1, static_cast<int>(std::lround(config.frontier_node_spacing_m / g.resolution)));
  const int bw = (w + b - 1) / b, bh = (h + b - 1) / b;
  std::vector<int> block_cluster(static_cast<std::size_t>(bw) * bh, -1);
  for (const std::size_t i : found) {
    const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
    int& c = block_cluster[static_cast<std::size_t>(y / b) * bw + x / b];
    if (c < 0) c = out.labels.data()[i] - 1;
  }
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      const int cluster = block_cluster[static_cast<std::size_t>(by) * bw + bx];
      if (cluster < 0) continue;
      const Cell centre{std::min(w - 1, bx * b + b / 2), std::min(h - 1, by * b + b / 2)};
      out.nodes.push_back({{bx, by}, centre, g.cell_center(centre), cluster});
    }
  return out;
}

}  // namespace comap::mapping
