#pragma once
// What the live view sends, channel by channel: ids, topics, JSON Schemas,
// and the JSON messages built from plain values (the node fills them from
// DDS; nothing here knows DDS). The map is a foxglove.Grid, so Foxglove
// Studio draws it as it is; the rest are comap's own small schemas.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "comap/core/pose2.hpp"
#include "comap/core/occupancy_map.hpp"
#include "comap/view/foxglove.hpp"

namespace comap::view {

enum ChannelId : std::uint32_t {
  kMapChannel = 1,           ///< "map": foxglove.Grid, cell values 0 unknown, 1 free, 2 occupied
  kRobotsChannel = 2,        ///< "robots": poses, goals, colours
  kTrajectoriesChannel = 3,  ///< "trajectories": each robot's path, thinned
  kFrontiersChannel = 4,     ///< "frontiers": the frontier nodes of the map
  kEpisodeChannel = 5,       ///< "episode": step, coverage and its curve
  kServicesChannel = 6,      ///< "services": each service's health, the planners' policy
  kFleetReplyChannel = 7,    ///< "fleet/reply": the simulator's answers to this view's requests
  kMapTilesChannel = 8,      ///< "map/tiles": what changed since the last "map", as tiles
  kMapRecentChannel = 9,     ///< "map/recent": foxglove.Grid of the box that changed since the last "map"
};

/// Client topics: {"near": ID} or {"x": X, "y": Y, "theta": T} or {} (anywhere free), each with an optional "id".
inline constexpr const char* kAddRobotTopic = "fleet/add";
/// {"id": ID}
inline constexpr const char* kRemoveRobotTopic = "fleet/remove";

/// Every channel the view advertises, with its schema.
std::vector<Channel> view_channels();

std::string base64(std::string_view bytes);

/// Which map a map message shows: `time_ns` (wall clock) is when the view
/// took that version from DDS, so a client on the same clock can tell how
/// old what it draws is; `map_id` counts the whole maps sent (the tiles
/// after one name it); `version` is the fused map's version on DDS
/// (map/updates).
struct MapStamp {
  std::uint64_t time_ns{0};
  std::uint32_t map_id{0};
  std::uint32_t version{0};
};

/// foxglove.Grid of the map: one uint8 field "state" per cell, rows along +y
/// from the grid's origin, cell_size the resolution; two extra fields,
/// "map_id" and "map_version", from `stamp`.
std::string map_message(const OccupancyMap& map, const MapStamp& stamp);

/// The map as it changed since `base` (the map of the last map_message,
/// same geometry): every tile of `tile` x `tile` cells in which a cell
/// differs, with its cells' states. Cumulative, so that a client that
/// missed the tiles before (the view drops intermediate messages for a slow
/// client) still holds the whole map with the newest message alone.
std::string map_tiles_message(const OccupancyMap& base, const OccupancyMap& now, const MapStamp& stamp, int tile = 32);

/// The same change for clients that draw only the latest message of a
/// topic, as Foxglove Studio does: a foxglove.Grid of the smallest box that
/// holds every cell that differs from `base`, placed by its pose 1 cm above
/// the whole map, so the two topics drawn together show the map now. When
/// no cell differs, the box is the map's first cell, so that it replaces a
/// client's older box (one that a new whole map would leave stale).
std::string map_recent_message(const OccupancyMap& base, const OccupancyMap& now, const MapStamp& stamp);

struct RobotState {
  std::string id;
  Pose2 pose;
  std::optional<Point2> goal;
  std::string source;  ///< "sim", or the process that announced it
  int colour{0};       ///< index in the legend's palette: the order robots joined
};
std::string robots_message(int step, const std::vector<RobotState>& robots);

struct RobotPath {
  std::string id;
  std::vector<Point2> points;  ///< thinned: a point every `spacing` metres at least
};
std::string trajectories_message(const std::vector<RobotPath>& paths);

std::string frontiers_message(const std::vector<Point2>& nodes);

struct EpisodeState {
  std::uint32_t episode{0};
  std::string scene;
  int step{0}, max_steps{0};
  double coverage_pct{0}, explored_m2{0}, scene_area_m2{0};
  bool done{false};
  std::string reason;
  std::vector<std::pair<int, double>> coverage;  ///< (step, %) thinned to at most kCurvePoints
};
inline constexpr std::size_t kCurvePoints = 500;
std::string episode_message(const EpisodeState& episode);

struct ServiceState {
  std::string service, kind, state, detail;
  int pid{0};
  std::uint32_t step{0}, restarts{0}, rejected{0};
};
/// `policy_version`: the planner's policy version (0: none, a classic planner).
std::string services_message(const std::vector<ServiceState>& services, std::uint32_t policy_version);

std::string fleet_reply_message(const std::string& action, bool ok, const std::string& robot_id, const std::string& error);

/// Adds `p` to `path` if it lies at least `spacing` metres from its last point.
void thin_append(std::vector<Point2>& path, Point2 p, double spacing);
/// At most `max_points` of the curve, evenly spaced, the last always kept.
std::vector<std::pair<int, double>> thin_curve(const std::vector<std::pair<int, double>>& curve, std::size_t max_points);

}  // namespace comap::view
