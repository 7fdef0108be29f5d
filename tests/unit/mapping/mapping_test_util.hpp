#pragma once
// Real depth from the simulator's renderer for mapping tests.

#include <map>
#include <stdexcept>
#include <vector>

#include "comap/core/rng.hpp"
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

/// Robots driven at random through `scene` (forward; a left turn after a
/// bump and one time in five), each known to `mapper` from its spawn on: a
/// fleet to map a whole run from.
class RandomWalk {
 public:
  RandomWalk(const Scene& scene, Mapper& mapper, std::uint64_t seed, int robots = 3)
      : fleet_(scene, Config{}), rng_(seed) {
    for (int i = 0; i < robots; ++i) {
      const auto id = fleet_.add_robot().value();
      if (!mapper.add_robot(id, fleet_.robot(id)->pose).ok()) throw std::runtime_error("mapper refused a robot");
    }
  }
  /// Steps every robot once and returns their frames.
  std::vector<DepthFrame> step() {
    std::map<RobotId, Action> actions;
    for (const auto& id : fleet_.robot_ids())
      actions[id] = fleet_.robot(id)->bumped || rng_.bernoulli(0.2) ? Action::kTurnLeft : Action::kMoveForward;
    fleet_.step(actions);
    std::vector<DepthFrame> frames;
    for (const auto& o : fleet_.observe()) frames.push_back(frame_of(o, fleet_.camera()));
    return frames;
  }

 private:
  sim::FleetSim fleet_;
  Rng rng_;
};

}  // namespace comap::mapping::testing
