#pragma once
// The fleet simulator: TurtleBot-like robots as Bullet rigid bodies in a
// static scene, moved by discrete noisy actions through physics substeps (so
// they collide with walls, furniture and each other), each with a depth
// camera that sees the scene and the other robots.
//
// Robots join and leave between any two steps. Everything random (spawns,
// actuation noise) comes from the seed: the same seed and the same calls give
// the same run. Not thread-safe: one caller at a time.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comap/core/action.hpp"
#include "comap/core/config.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"
#include "comap/core/scene.hpp"
#include "comap/sim/camera.hpp"

namespace comap::sim {

struct BulletSceneShape;

/// How to place a new robot. With neither pose nor near: the first robot goes
/// to a random free pose, later ones within spawn_radius_m geodesic of every
/// robot already there (paper: λ_r = 3 m), or, once the fleet is too large for
/// that, of at least one of them.
struct SpawnRequest {
  std::optional<RobotId> id{};     ///< empty: the simulator names it robot_<n>
  std::optional<Pose2> pose{};     ///< an exact pose, checked for collisions
  std::optional<RobotId> near{};   ///< within spawn_radius_m geodesic of this robot
};

struct RobotState {
  RobotId id;
  Pose2 pose;
  bool bumped{false};          ///< the last action was blocked by a collision
  Action last_action{Action::kStop};
  int steps_alive{0};
};

struct Observation {
  RobotId id;
  int step{0};
  Pose2 pose;          ///< the robot's pose when the image was taken
  CameraPose camera;
  bool bumped{false};
  DepthImage depth;    ///< metres along the optical axis, rounded to millimetres; 0 = no return
};

struct StepReport {
  int step{0};                       ///< the step number after this step
  std::vector<RobotId> unknown_ids;  ///< actions for robots that do not exist (ignored)
};

class FleetSim final {
 public:
  FleetSim(Scene scene, const Config& config);
  ~FleetSim();
  FleetSim(const FleetSim&) = delete;
  FleetSim& operator=(const FleetSim&) = delete;

  /// Back to step 0 with no robots, as a simulator built anew with this seed
  /// would be, keeping what is costly to build: the renderer's BVH, the
  /// physics' scene shape, the rasterised free space.
  void reset(std::uint64_t seed);

  const Scene& scene() const { return scene_; }
  const CameraModel& camera() const { return camera_; }
  int step_count() const { return step_; }

  /// Adds a robot. Errors (as values): a duplicate or empty id, a pose in an
  /// obstacle, outside the scene or on another robot, an unknown `near`
  /// robot, or no free spot left.
  Result<RobotId> add_robot(const SpawnRequest& request = {});
  Result<void> remove_robot(const RobotId& id);

  /// Robot ids in the order they joined.
  std::vector<RobotId> robot_ids() const;
  std::optional<RobotState> robot(const RobotId& id) const;
  std::size_t robot_count() const;

  /// Executes one action per robot (a robot without one stops) through
  /// physics substeps.
  StepReport step(const std::map<RobotId, Action>& actions);

  /// Renders every robot's depth camera at the current poses, in whole
  /// millimetres as a depth camera reports them (core/depth_mm.hpp).
  std::vector<Observation> observe();

 private:
  struct Robot;
  struct Physics;

  Result<Pose2> choose_spawn_pose(const SpawnRequest& request, Rng& rng) const;
  Result<void> check_pose_free(const Pose2& pose) const;
  std::vector<double> geodesic_from(Point2 start, double max_distance) const;

  Scene scene_;
  Config config_;
  CameraModel camera_;
  CameraModel traced_camera_;  ///< camera_ with its rays cut where the depth is no longer read (sim.depth_reach)
  Rng rng_;
  GridMap<std::uint8_t> body_free_;  ///< body-free centres (any region), for pose checks
  std::unique_ptr<BulletSceneShape> statics_shape_;
  std::unique_ptr<Physics> physics_;
  std::unique_ptr<DepthRenderer> renderer_;
  std::vector<std::unique_ptr<Robot>> robots_;
  std::uint64_t robots_added_{0};
  int step_{0};
};

}  // namespace comap::sim
