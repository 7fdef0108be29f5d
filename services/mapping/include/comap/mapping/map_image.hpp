#pragma once
// Map pictures (PNG through OpenCV), north up: unknown grey, free white,
// occupied black, frontiers, robots, trajectories and goals on top, with a
// legend (each robot's colour and id; start, end and goal markers) and a
// scale bar below the map. The evaluation's figures (the paper's Figure 3)
// and the demo's map.png are drawn with this.

#include <string>
#include <vector>

#include "comap/core/occupancy_map.hpp"

namespace comap::mapping {

struct RobotDrawing {
  Pose2 pose;                     ///< where it ends: a filled disc with its heading
  std::vector<Point2> trajectory; ///< from its start (a ring) to its pose
  std::vector<Point2> goals;      ///< crosses
  std::string label;              ///< its id in the legend; empty: "robot <i>"
};

struct MapDrawing {
  const GridMap<std::uint8_t>* frontiers{nullptr};  ///< optional frontier cells
  std::vector<RobotDrawing> robots;                 ///< each in its own colour
  double robot_radius_m{0.18};
  int pixels_per_cell{2};
  bool crop_to_explored{false};  ///< draw only the explored part (plus a margin)
  bool legend{true};             ///< the legend and the scale bar under the map
};

/// Throws comap::Exception when the file cannot be written.
void write_map_png(const OccupancyMap& map, const std::string& path, const MapDrawing& drawing = {});

}  // namespace comap::mapping
