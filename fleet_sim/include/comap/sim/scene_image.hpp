#pragma once
// Pictures of scenes and depth images (PNG, through OpenCV), for docs and for
// looking at what the simulator made.

#include <string>
#include <vector>

#include "comap/core/pose2.hpp"
#include "comap/core/scene.hpp"
#include "comap/sim/camera.hpp"

namespace comap::sim {

/// Top view, north up: explorable floor light, other floor white, boxes grey
/// by height (darker = taller), robots as red discs with a heading tick.
/// `pixels_per_cell` scales the image. Throws comap::Exception if the file cannot be written.
void write_scene_png(const Scene& scene, const std::string& path, const std::vector<Pose2>& robots = {},
                     double robot_radius_m = 0.18, int pixels_per_cell = 2);

/// A depth image, near = bright, no return = black.
void write_depth_png(const DepthImage& depth, const CameraModel& camera, const std::string& path);

}  // namespace comap::sim
