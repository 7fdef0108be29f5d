#pragma once
// Renders real depth with the simulator's renderer for mapping tests.

#include "comap/mapping/mapper.hpp"
#include "comap/sim/camera.hpp"
#include "comap/sim/fleet_sim.hpp"

namespace comap::mapping::testing {

inline Intrinsics intrinsics_of(const sim::CameraModel& c) { return {c.width, c.height, c.fx, c.fy, c.cx, c.cy}; }

inline DepthFrame frame_of(const sim::Observation& o, const sim::CameraModel& cam) {
  return {o.id, o.step, o.pose, o.camera.height_m, intrinsics_of(cam), o.depth};
}

/// One depth frame of a camera at `pose` (0.5 m up) in `scene`, with `others` as robot bodies.
inline DepthFrame render_frame(const Scene& scene, const RobotId& id, const Pose2& pose,
                               const std::vector<Point2>& others = {}) {
  const auto renderer = sim::make_renderer("embree", scene);
  const sim::CameraModel cam = sim::CameraModel::from_config({});
  std::vector<sim::Cylinder> bodies{{pose.translation(), 0.18, 0.5}};
  for (const Point2& o : others) bodies.push_back({o, 0.18, 0.5});
  std::vector<sim::DepthImage> out;
  renderer->render(cam, {sim::View{{pose, 0.5}, 0}}, bodies, out);
  return {id, 0, pose, 0.5, intrinsics_of(cam), out[0]};
}

}  // namespace comap::mapping::testing
