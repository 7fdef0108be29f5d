#include "comap/mapping/mapper.hpp"

#include <pcl/common/transforms.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace comap::mapping {
namespace {

// A point this close to another robot's centre (beyond its radius), and no
// higher than its top plus this, lies on that robot's body.
constexpr double kBodyMargin = 0.06;
// How far an obstacle point is stepped into its surface (well under a cell).
constexpr double kSurfaceStep = 0.02;

}  // namespace

struct Mapper::Scratch {
  pcl::PointCloud<pcl::PointXYZ> camera;
  pcl::PointCloud<pcl::PointXYZ> world;
  std::vector<int> columns;  ///< the image column of each point of `camera`
  std::vector<double> free_depth;
};

Mapper::~Mapper() = default;
Mapper::Mapper(Mapper&&) noexcept = default;
Mapper::Mapper(const Mapper& o)
    : mapping_(o.mapping_),
      robot_(o.robot_),
      static_(o.static_),
      fused_(o.fused_),
      robot_cover_(o.robot_cover_),
      dirty_tiles_(o.dirty_tiles_),
      tile_(o.tile_),
      robots_(o.robots_),
      rejections_(o.rejections_),
      changed_(o.changed_),
      keep_newly_explored_(o.keep_newly_explored_),
      newly_explored_(o.newly_explored_),
      scratch_(std::make_unique<Scratch>()) {}

Mapper::Mapper(const GridGeometry& geometry, const MappingConfig& mapping, const RobotConfig& robot)
    : mapping_(mapping),
      robot_(robot),
      static_(geometry),
      fused_(geometry),
      robot_cover_(geometry, 0),
      tile_(mapping.tile_size_cells),
      scratch_(std::make_unique<Scratch>()) {
  const int tx = (geometry.width + tile_ - 1) / tile_, ty = (geometry.height + tile_ - 1) / tile_;
  dirty_tiles_ = GridMap<std::uint8_t>(GridGeometry{tx, ty, geometry.resolution * tile_, geometry.origin}, 0);
}

void Mapper::refresh_cell(Cell c) {
  const bool covered = robot_cover_[c] > 0;
  const std::uint8_t explored = static_.explored()[c] | covered;
  const std::uint8_t occupied = static_.occupied()[c] | covered;
  if (fused_.explored()[c] == explored && fused_.occupied()[c] == occupied) return;
  if (keep_newly_explored_ && explored && !fused_.explored()[c]) newly_explored_.push_back(c);
  fused_.explored()[c] = explored;
  fused_.occupied()[c] = occupied;
  dirty_tiles_(c.x / tile_, c.y / tile_) = 1;
  ++changed_;
}

void Mapper::stamp_robot(const Pose2& pose, int delta) {
  for_each_cell_in_disc(static_.geometry(), pose.translation(), robot_.radius_m, [&](Cell c) {
    // A robot stands on open floor: its cells are known free once it leaves.
    static_.explored()[c] = 1;
    robot_cover_[c] = static_cast<std::uint8_t>(robot_cover_[c] + delta);
    refresh_cell(c);
  });
}

Result<void> Mapper::add_robot(const RobotId& id, const Pose2& pose) {
  if (robots_.count(id)) return make_error(ErrorCode::kAlreadyExists, "mapper: robot '" + id.str() + "' already known");
  if (!pose.is_finite()) return make_error(ErrorCode::kInvalidArgument, "mapper: robot '" + id.str() + "' has a NaN pose");
  robots_[id] = pose;
  stamp_robot(pose, +1);
  return {};
}

Result<void> Mapper::restore(const OccupancyMap& static_map, const std::map<RobotId, Pose2>& robots) {
  if (!robots_.empty()) return make_error(ErrorCode::kFailedPrecondition, "mapper: restore on a mapper with robots");
  const GridGeometry& a = static_map.geometry();
  const GridGeometry& b = static_.geometry();
  if (a.width != b.width || a.height != b.height || a.resolution != b.resolution || a.origin != b.origin)
    return make_error(ErrorCode::kInvalidArgument, "mapper: the saved map's geometry is not this mapper's");
  for (const auto& [id, pose] : robots)
    if (!pose.is_finite()) return make_error(ErrorCode::kInvalidArgument, "mapper: robot '" + id.str() + "' has a NaN pose");
  static_ = static_map;
  fused_ = static_map;
  for (const auto& [id, pose] : robots) {
    robots_[id] = pose;
    stamp_robot(pose, +1);
  }
  return {};
}

Result<void> Mapper::remove_robot(const RobotId& id) {
  const auto it = robots_.find(id);
  if (it == robots_.end()) return make_error(ErrorCode::kNotFound, "mapper: no robot '" + id.str() + "'");
  stamp_robot(it->second, -1);
  robots_.erase(it);
  return {};
}

Result<void> Mapper::update_pose(const RobotId& id, const Pose2& pose) {
  const auto it = robots_.find(id);
  if (it == robots_.end()) {
    ++rejections_.unknown_robot;
    return make_error(ErrorCode::kNotFound, "mapper: pose for unknown robot '" + id.str() + "'");
  }
  if (!pose.is_finite()) {
    ++rejections_.bad_pose;
    return make_error(ErrorCode::kInvalidArgument, "mapper: NaN pose for robot '" + id.str() + "'");
  }
  if (it->second == pose) return {};
  stamp_robot(it->second, -1);
  it->second = pose;
  stamp_robot(pose, +1);
  return {};
}

Result<void> Mapper::check_frame(const DepthFrame& f) {
  auto refuse = [&](std::uint64_t& counter, ErrorCode code, const std::string& why) -> Result<void> {
    ++counter;
    spdlog::warn("mapper: frame of robot '{}' at step {} refused: {} ({} frames refused so far)", f.robot.str(), f.step,
                 why, rejections_.frames_rejected());
    return make_error(code, "frame of robot '" + f.robot.str() + "' at step " + std::to_string(f.step) + ": " + why);
  };
  if (!robots_.count(f.robot)) return refuse(rejections_.unknown_robot, ErrorCode::kNotFound, "unknown robot");
  const auto& k = f.intrinsics;
  if (k.width <= 0 || k.height <= 0 ||
      f.depth.size() != static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height))
    return refuse(rejections_.bad_size, ErrorCode::kInvalidArgument,
                  "depth has " + std::to_string(f.depth.size()) + " values for a " + std::to_string(k.width) + " x " +
                      std::to_string(k.height) + " image");
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.fx) || !std::isfinite(k.fy) || !std::isfinite(k.cx) ||
      !std::isfinite(k.cy))
    return refuse(rejections_.bad_intrinsics, ErrorCode::kInvalidArgument, "focal lengths must be finite and > 0");
  if (!f.pose.is_finite() || !std::isfinite(f.camera_height_m))
    return refuse(rejections_.bad_pose, ErrorCode::kInvalidArgument, "the pose or camera height is not finite");
  return {};
}

Result<IntegrateReport> Mapper::integrate(const DepthFrame& f) {
  std::vector<Point2> others;
  for (const auto& [id, pose] : robots_)
    if (id != f.robot) others.push_back(pose.translation());
  return integrate(f, others);
}

Result<IntegrateReport> Mapper::integrate(const DepthFrame& f, const std::vector<Point2>& others) {
  if (auto ok = check_frame(f); !ok) return ok.error();
  if (auto moved = update_pose(f.robot, f.pose); !moved) return moved.error();

  const auto& k = f.intrinsics;
  const double range = mapping_.range_m;
  const double band_lo = mapping_.floor_offset_m, band_hi = robot_.height_m + mapping_.head_offset_m;
  const double h = f.camera_height_m;
  IntegrateReport report;

  // The camera-frame cloud of the hits in range (x right, y down, z
  // forward), and the image column of each point.
  pcl::PointCloud<pcl::PointXYZ>& cloud = scratch_->camera;
  std::vector<int>& columns = scratch_->columns;
  cloud.clear();
  columns.clear();
  // Per column, how far along its ground ray the space is definitively free.
  std::vector<double>& free_depth = scratch_->free_depth;
  free_depth.assign(k.width, 0.0);
  for (int v = 0; v < k.height; ++v) {
    const double yc = (v - k.cy) / k.fy;
    // An upward ray leaves the obstacle band here: beyond, it may pass over one.
    const double leave_band = yc < 0 ? (band_hi - h) / -yc : std::numeric_limits<double>::infinity();
    for (int u = 0; u < k.width; ++u) {
      const float d = f.depth[static_cast<std::size_t>(v) * k.width + u];
      if (!std::isfinite(d) || d < 0.0f) {
        ++report.bad_pixels;
        continue;
      }
      const bool hit = d > 0.0f && d <= range;
      const double visible = hit ? d : range;  // no return or too far: free up to the range
      free_depth[u] = std::max(free_depth[u], std::min(visible, leave_band));
      if (hit) {
        const double xc = (u - k.cx) / k.fx;
        cloud.push_back(pcl::PointXYZ(static_cast<float>(xc * d), static_cast<float>(yc * d), d));
        columns.push_back(u);
      }
    }
  }
  cloud.is_dense = true;
  report.points = cloud.size();

  // Camera to world: the camera axes (right, down, forward) in world terms.
  const double c = std::cos(f.pose.theta), s = std::sin(f.pose.theta);
  Eigen::Affine3f world_T_camera = Eigen::Affine3f::Identity();
  world_T_camera.matrix() << static_cast<float>(s), 0.0f, static_cast<float>(c), static_cast<float>(f.pose.x),
      static_cast<float>(-c), 0.0f, static_cast<float>(s), static_cast<float>(f.pose.y), 0.0f, -1.0f, 0.0f,
      static_cast<float>(h), 0.0f, 0.0f, 0.0f, 1.0f;
  pcl::PointCloud<pcl::PointXYZ>& world = scratch_->world;
  pcl::transformPointCloud(cloud, world, world_T_camera);

  const auto& g = static_.geometry();
  const std::size_t changed_before = changed_;

  // Free space: one ray in the plane per image column, from the camera to the
  // farthest definitively visible point of that column.
  for (int u = 0; u < k.width; ++u) {
    if (free_depth[u] <= 0) continue;
    const double xc = (u - k.cx) / k.fx;
    const double dx = c + xc * s, dy = s - xc * c;  // ground direction per metre of depth
    const double length = free_depth[u] * std::hypot(dx, dy);
    const double ux = dx / std::hypot(dx, dy), uy = dy / std::hypot(dx, dy);
    // Amanatides-Woo traversal of every cell the segment touches.
    const double gx = (f.pose.x - g.origin.x) / g.resolution, gy = (f.pose.y - g.origin.y) / g.resolution;
    int cx = static_cast<int>(std::floor(gx)), cy = static_cast<int>(std::floor(gy));
    const int step_x = ux > 0 ? 1 : -1, step_y = uy > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double tdx = ux != 0 ? g.resolution / std::abs(ux) : inf, tdy = uy != 0 ? g.resolution / std::abs(uy) : inf;
    double tx = ux != 0 ? ((ux > 0 ? cx + 1 - gx : gx - cx) * g.resolution) / std::abs(ux) : inf;
    double ty = uy != 0 ? ((uy > 0 ? cy + 1 - gy : gy - cy) * g.resolution) / std::abs(uy) : inf;
    for (double t = 0; t <= length;) {
      if (cx < 0 || cy < 0 || cx >= g.width || cy >= g.height) break;
      std::uint8_t& e = static_.explored()(cx, cy);
      if (!e) {
        e = 1;
        refresh_cell({cx, cy});
      }
      if (tx < ty) t = tx, tx += tdx, cx += step_x;
      else t = ty, ty += tdy, cy += step_y;
    }
  }

  // Obstacles and floor at the observed points; never another robot's body.
  const double body_reach2 = std::pow(robot_.radius_m + kBodyMargin, 2), body_top = robot_.height_m + kBodyMargin;
  // Each column's ground direction, for stepping obstacle points into their surface.
  std::vector<Point2> column_dir(k.width);
  for (int u = 0; u < k.width; ++u) {
    const double xc = (u - k.cx) / k.fx, dx = c + xc * s, dy = s - xc * c, n = std::hypot(dx, dy);
    column_dir[u] = {dx / n, dy / n};
  }
  for (std::size_t i = 0; i < world.points.size(); ++i) {
    const pcl::PointXYZ& p = world.points[i];
    Point2 at{p.x, p.y};
    bool on_robot = false;
    if (p.z <= body_top)
      for (const Point2& o : others) on_robot |= (at.x - o.x) * (at.x - o.x) + (at.y - o.y) * (at.y - o.y) <= body_reach2;
    if (on_robot || p.z > band_hi) continue;
    const bool obstacle = p.z >= band_lo;
    if (obstacle) {
      // A point on a surface lies on the border of the cell behind it: step
      // it into the surface along the ray, so that it marks that cell and not
      // the free one in front (which would thicken walls by a cell and close
      // narrow passages in the map).
      at = at + kSurfaceStep * column_dir[static_cast<std::size_t>(columns[i])];
    }
    const Cell cell = g.world_to_cell(at);
    if (!g.contains(cell)) continue;
    std::uint8_t& e = static_.explored()[cell];
    std::uint8_t& o = static_.occupied()[cell];
    if (!e || (obstacle && !o)) {
      e = 1;
      o |= obstacle;
      refresh_cell(cell);
    }
  }
  report.cells_changed = changed_ - changed_before;
  if (report.bad_pixels) {
    rejections_.bad_pixels += report.bad_pixels;
    spdlog::warn("mapper: frame of robot '{}' at step {}: skipped {} NaN, infinite or negative depth values",
                 f.robot.str(), f.step, report.bad_pixels);
  }
  return report;
}

std::size_t Mapper::integrate_all(const std::vector<DepthFrame>& frames) {
  for (const DepthFrame& f : frames)
    if (has_robot(f.robot) && f.pose.is_finite()) (void)update_pose(f.robot, f.pose);
  std::size_t integrated = 0;
  for (const DepthFrame& f : frames) integrated += integrate(f).ok();
  return integrated;
}

std::vector<Cell> Mapper::take_changed_tiles() {
  std::vector<Cell> tiles;
  for (int y = 0; y < dirty_tiles_.height(); ++y)
    for (int x = 0; x < dirty_tiles_.width(); ++x)
      if (dirty_tiles_(x, y)) {
        tiles.push_back({x, y});
        dirty_tiles_(x, y) = 0;
      }
  return tiles;
}

}  // namespace comap::mapping
