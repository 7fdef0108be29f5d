#pragma once
// Depth frames from every robot fused into one occupancy map (paper 4.1, 5.1).
//
// Per frame: depth pixels are back-projected into a PCL cloud in the camera
// frame and moved to the world frame. A point between the floor + 5 cm and
// the robot's head + 8 cm marks its cell occupied; a floor point marks its
// cell free; every cell on the way from the camera to the end of the
// definitively visible space (the observed point, or the mapping range,
// 3.2 m, if nothing nearer was hit) is free, for as long as the ray stays
// inside that height band (above it, the ray could pass over an obstacle).
// Evidence accumulates: explored and occupied only ever grow (so fusing
// robots is the union of their maps), except where robots stand.
//
// Robots: points on another robot's body are never written as obstacles;
// the cells a robot covers read occupied while it stands there and open
// again (free) when it leaves. map() is the fused map with robots in it;
// static_map() is the same without them.
//
// The camera is level (no pitch or roll), as on the simulated robots: then
// all pixels of one image column share one ray in the plane, and the free
// space of a frame is cast along one ray per column.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/occupancy_map.hpp"
#include "comap/core/result.hpp"

namespace comap::mapping {

struct Intrinsics {
  int width{0};
  int height{0};
  double fx{0}, fy{0}, cx{0}, cy{0};
};

/// One depth image and where it was taken. Depth is metres along the optical
/// axis, row-major, 0 = no return.
struct DepthFrame {
  RobotId robot;
  int step{0};
  Pose2 pose;                  ///< the robot's pose; the camera sits on its centre, facing its heading
  double camera_height_m{0.5};
  Intrinsics intrinsics;
  std::vector<float> depth;
};

/// Why frames or pixels were refused, counted since the mapper was made.
struct RejectionCounts {
  std::uint64_t unknown_robot{0};
  std::uint64_t bad_size{0};        ///< depth.size() != width x height, or a zero size
  std::uint64_t bad_intrinsics{0};  ///< non-finite or non-positive focal lengths
  std::uint64_t bad_pose{0};        ///< NaN or infinite pose or camera height
  std::uint64_t bad_pixels{0};      ///< NaN, infinite or negative depth values (the pixel is skipped)
  std::uint64_t frames_rejected() const { return unknown_robot + bad_size + bad_intrinsics + bad_pose; }
};

struct IntegrateReport {
  std::size_t points{0};        ///< valid points within the mapping range
  std::size_t bad_pixels{0};
  std::size_t cells_changed{0};
};

class Mapper final {
 public:
  /// `geometry` is the map's (the paper's: 480 x 480 cells of 10 cm).
  Mapper(const GridGeometry& geometry, const MappingConfig& mapping = {}, const RobotConfig& robot = {});
  ~Mapper();
  Mapper(const Mapper& other);
  Mapper& operator=(const Mapper&) = delete;
  Mapper(Mapper&&) noexcept;

  /// A robot the mapper takes frames from; its body is in the map from now on.
  Result<void> add_robot(const RobotId& id, const Pose2& pose);
  /// The robot leaves: its cells open again.
  Result<void> remove_robot(const RobotId& id);
  /// Moves a robot's body in the map (frames do this for their own robot).
  Result<void> update_pose(const RobotId& id, const Pose2& pose);
  bool has_robot(const RobotId& id) const { return robots_.count(id) != 0; }
  /// The robots and where their bodies stand.
  const std::map<RobotId, Pose2>& robots() const { return robots_; }
  /// Starts a new mapper from a saved state (static_map() and robots() of
  /// another): what it maps from here on is what that one would have. Only
  /// on a mapper that has no robots yet; the geometry must match.
  Result<void> restore(const OccupancyMap& static_map, const std::map<RobotId, Pose2>& robots);

  /// Integrates one frame. A malformed frame (unknown robot, size mismatch,
  /// bad intrinsics, NaN pose) is refused whole, counted and logged, and the
  /// map is left as it was; bad pixels are skipped and counted.
  Result<IntegrateReport> integrate(const DepthFrame& frame);
  /// The same, the points on a robot's body left out for robots standing at
  /// these positions instead of the others this mapper knows: a robot that
  /// maps alone tells the robots it sees from walls, and knows no more of
  /// them (the decentralised episode).
  Result<IntegrateReport> integrate(const DepthFrame& frame, const std::vector<Point2>& other_robots);

  /// Moves every robot to its frame's pose first, then integrates each frame,
  /// so no frame sees another robot where it was a step ago. Returns how many
  /// frames were integrated.
  std::size_t integrate_all(const std::vector<DepthFrame>& frames);

  const OccupancyMap& map() const { return fused_; }
  const OccupancyMap& static_map() const { return static_; }
  const RejectionCounts& rejections() const { return rejections_; }

  /// Tiles (tile_size_cells square) of map() changed since the last call, and clears them.
  std::vector<Cell> take_changed_tiles();
  int tile_size() const { return tile_; }

  /// From now on, keeps the cells of map() that become explored, for
  /// take_newly_explored(): a caller can then keep a count over the map up to
  /// date instead of recounting it every step.
  void keep_newly_explored() { keep_newly_explored_ = true; }
  /// The cells of map() that became explored since the last call (or since
  /// keep_newly_explored()), each once: an explored cell stays explored,
  /// until a restore().
  std::vector<Cell> take_newly_explored() { return std::exchange(newly_explored_, {}); }

 private:
  struct Scratch;  // per-frame buffers (PCL clouds), kept to avoid reallocating them

  void stamp_robot(const Pose2& pose, int delta);
  void refresh_cell(Cell c);
  Result<void> check_frame(const DepthFrame& frame);

  MappingConfig mapping_;
  RobotConfig robot_;
  OccupancyMap static_;
  OccupancyMap fused_;
  GridMap<std::uint8_t> robot_cover_;  ///< how many robot bodies cover each cell
  GridMap<std::uint8_t> dirty_tiles_;
  int tile_;
  std::map<RobotId, Pose2> robots_;
  RejectionCounts rejections_;
  std::size_t changed_{0};
  bool keep_newly_explored_{false};
  std::vector<Cell> newly_explored_;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace comap::mapping
