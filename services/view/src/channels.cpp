#include "comap/view/channels.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "comap/core/result.hpp"

namespace comap::view {

using nlohmann::json;

namespace {

json point_schema() {
  return {{"type", "object"}, {"properties", {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}}}};
}

json object_schema(json properties) { return {{"type", "object"}, {"properties", std::move(properties)}}; }

json array_of(json items) { return {{"type", "array"}, {"items", std::move(items)}}; }

const json kNumber = {{"type", "number"}};
const json kInteger = {{"type", "integer"}};
const json kString = {{"type", "string"}};
const json kBool = {{"type", "boolean"}};
const json kBase64 = {{"type", "string"}, {"contentEncoding", "base64"}};

json timestamp_schema() { return object_schema({{"sec", kInteger}, {"nsec", kInteger}}); }

json grid_schema() {
  const json vec3 = object_schema({{"x", kNumber}, {"y", kNumber}, {"z", kNumber}});
  const json quat = object_schema({{"x", kNumber}, {"y", kNumber}, {"z", kNumber}, {"w", kNumber}});
  return object_schema({
      {"timestamp", timestamp_schema()},
      {"frame_id", kString},
      {"pose", object_schema({{"position", vec3}, {"orientation", quat}})},
      {"column_count", kInteger},
      {"cell_size", object_schema({{"x", kNumber}, {"y", kNumber}})},
      {"row_stride", kInteger},
      {"cell_stride", kInteger},
      {"fields", array_of(object_schema({{"name", kString}, {"offset", kInteger}, {"type", kInteger}}))},
      {"data", kBase64},
      {"map_id", kInteger},       // comap's: the map/tiles that follow name it
      {"map_version", kInteger},  // comap's: the fused map's version on DDS
  });
}

json xy(Point2 p) { return json::array({p.x, p.y}); }

/// A cell's value in the map messages: 0 unknown, 1 free, 2 occupied.
char state_at(const OccupancyMap& map, std::size_t i) {
  if (!map.explored().data()[i]) return 0;
  return map.occupied().data()[i] ? 2 : 1;
}

json timestamp(const MapStamp& stamp) {
  return {{"sec", stamp.time_ns / 1000000000ULL}, {"nsec", stamp.time_ns % 1000000000ULL}};
}

/// A foxglove.Grid of the `cols` x `rows` cells of `map` from cell (col0, row0), `z` metres up.
std::string grid_message(const OccupancyMap& map, int col0, int row0, int cols, int rows, const MapStamp& stamp,
                         double z) {
  const GridGeometry& g = map.geometry();
  std::string cells(static_cast<std::size_t>(cols) * rows, '\0');
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x)
      cells[static_cast<std::size_t>(y) * cols + x] = state_at(map, static_cast<std::size_t>(row0 + y) * g.width + col0 + x);
  constexpr int kUint8 = 1;  // foxglove.NumericType.UINT8
  return json{{"timestamp", timestamp(stamp)},
              {"frame_id", "map"},
              {"pose", {{"position", {{"x", g.origin.x + col0 * g.resolution}, {"y", g.origin.y + row0 * g.resolution}, {"z", z}}},
                        {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}}},
              {"column_count", cols},
              {"cell_size", {{"x", g.resolution}, {"y", g.resolution}}},
              {"row_stride", cols},
              {"cell_stride", 1},
              {"fields", json::array({{{"name", "state"}, {"offset", 0}, {"type", kUint8}}})},
              {"data", base64(cells)},
              {"map_id", stamp.map_id},
              {"map_version", stamp.version}}
      .dump();
}

void check_same_grid(const OccupancyMap& base, const OccupancyMap& now, const char* what) {
  if (base.geometry() != now.geometry())
    throw Exception(ErrorCode::kInvalidArgument, std::string(what) + ": the base map has another grid");
}

}  // namespace

std::vector<Channel> view_channels() {
  const json robot = object_schema({{"id", kString},
                                    {"x", kNumber},
                                    {"y", kNumber},
                                    {"theta", kNumber},
                                    {"goal", {{"type", {"object", "null"}}, {"properties", point_schema()["properties"]}}},
                                    {"source", kString},
                                    {"colour", kInteger}});
  const json xy_array = array_of(array_of(kNumber));
  return {
      {kMapChannel, "map", "foxglove.Grid", grid_schema().dump()},
      {kRobotsChannel, "robots", "comap.Robots", object_schema({{"step", kInteger}, {"robots", array_of(robot)}}).dump()},
      {kTrajectoriesChannel, "trajectories", "comap.Trajectories",
       object_schema({{"paths", array_of(object_schema({{"id", kString}, {"points", xy_array}}))}}).dump()},
      {kFrontiersChannel, "frontiers", "comap.Frontiers", object_schema({{"nodes", xy_array}}).dump()},
      {kEpisodeChannel, "episode", "comap.Episode",
       object_schema({{"episode", kInteger},
                      {"scene", kString},
                      {"step", kInteger},
                      {"max_steps", kInteger},
                      {"coverage_pct", kNumber},
                      {"explored_m2", kNumber},
                      {"scene_area_m2", kNumber},
                      {"done", kBool},
                      {"reason", kString},
                      {"coverage", xy_array}})
           .dump()},
      {kServicesChannel, "services", "comap.Services",
       object_schema({{"policy_version", kInteger},
                      {"services", array_of(object_schema({{"service", kString},
                                                           {"kind", kString},
                                                           {"state", kString},
                                                           {"detail", kString},
                                                           {"pid", kInteger},
                                                           {"step", kInteger},
                                                           {"restarts", kInteger},
                                                           {"rejected", kInteger}}))}})
           .dump()},
      {kFleetReplyChannel, "fleet/reply", "comap.FleetReply",
       object_schema({{"action", kString}, {"ok", kBool}, {"robot_id", kString}, {"error", kString}}).dump()},
      {kMapTilesChannel, "map/tiles", "comap.MapTiles",
       object_schema({{"timestamp", timestamp_schema()},
                      {"map_id", kInteger},
                      {"map_version", kInteger},
                      {"tiles", array_of(object_schema({{"col", kInteger},
                                                        {"row", kInteger},
                                                        {"width", kInteger},
                                                        {"height", kInteger},
                                                        {"data", kBase64}}))}})
           .dump()},
      {kMapRecentChannel, "map/recent", "foxglove.Grid", grid_schema().dump()},
  };
}

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto n = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                   static_cast<unsigned char>(bytes[i + 2]);
    out += {kAlphabet[(n >> 18) & 63], kAlphabet[(n >> 12) & 63], kAlphabet[(n >> 6) & 63], kAlphabet[n & 63]};
  }
  if (const std::size_t left = bytes.size() - i; left) {
    const auto n = (static_cast<unsigned char>(bytes[i]) << 16) |
                   (left == 2 ? static_cast<unsigned char>(bytes[i + 1]) << 8 : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += left == 2 ? kAlphabet[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string map_message(const OccupancyMap& map, const MapStamp& stamp) {
  const GridGeometry& g = map.geometry();
  return grid_message(map, 0, 0, g.width, g.height, stamp, 0.0);
}

std::string map_tiles_message(const OccupancyMap& base, const OccupancyMap& now, const MapStamp& stamp, int tile) {
  check_same_grid(base, now, "map tiles");
  const GridGeometry& g = now.geometry();
  json tiles = json::array();
  std::string cells;
  for (int ty = 0; ty * tile < g.height; ++ty)
    for (int tx = 0; tx * tile < g.width; ++tx) {
      const int x0 = tx * tile, y0 = ty * tile;
      const int w = std::min(tile, g.width - x0), h = std::min(tile, g.height - y0);
      bool changed = false;
      for (int y = y0; y < y0 + h && !changed; ++y)
        for (int x = x0; x < x0 + w && !changed; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * g.width + x;
          changed = state_at(base, i) != state_at(now, i);
        }
      if (!changed) continue;
      cells.assign(static_cast<std::size_t>(w) * h, '\0');
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          cells[static_cast<std::size_t>(y) * w + x] = state_at(now, static_cast<std::size_t>(y0 + y) * g.width + x0 + x);
      tiles.push_back({{"col", x0}, {"row", y0}, {"width", w}, {"height", h}, {"data", base64(cells)}});
    }
  return json{{"timestamp", timestamp(stamp)}, {"map_id", stamp.map_id}, {"map_version", stamp.version}, {"tiles", tiles}}.dump();
}

std::string map_recent_message(const OccupancyMap& base, const OccupancyMap& now, const MapStamp& stamp) {
  check_same_grid(base, now, "map recent");
  const GridGeometry& g = now.geometry();
  int x0 = g.width, y0 = g.height, x1 = -1, y1 = -1;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * g.width + x;
      if (state_at(base, i) == state_at(now, i)) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  if (x1 < 0) x0 = x1 = y0 = y1 = 0;  // one cell, as it is on both: it replaces an older box
  constexpr double kAboveTheWholeMap = 0.01;  // m: drawn over "map", not fighting it for the same depth
  return grid_message(now, x0, y0, x1 - x0 + 1, y1 - y0 + 1, stamp, kAboveTheWholeMap);
}

std::string robots_message(int step, const std::vector<RobotState>& robots) {
  json list = json::array();
  for (const RobotState& r : robots)
    list.push_back({{"id", r.id},
                    {"x", r.pose.x},
                    {"y", r.pose.y},
                    {"theta", r.pose.theta},
                    {"goal", r.goal ? json{{"x", r.goal->x}, {"y", r.goal->y}} : json(nullptr)},
                    {"source", r.source},
                    {"colour", r.colour}});
  return json{{"step", step}, {"robots", list}}.dump();
}

std::string trajectories_message(const std::vector<RobotPath>& paths) {
  json list = json::array();
  for (const RobotPath& p : paths) {
    json points = json::array();
    for (const Point2& q : p.points) points.push_back(xy(q));
    list.push_back({{"id", p.id}, {"points", points}});
  }
  return json{{"paths", list}}.dump();
}

std::string frontiers_message(const std::vector<Point2>& nodes) {
  json list = json::array();
  for (const Point2& p : nodes) list.push_back(xy(p));
  return json{{"nodes", list}}.dump();
}

std::string episode_message(const EpisodeState& e) {
  json curve = json::array();
  for (const auto& [step, pct] : e.coverage) curve.push_back(json::array({step, pct}));
  return json{{"episode", e.episode},       {"scene", e.scene},
              {"step", e.step},             {"max_steps", e.max_steps},
              {"coverage_pct", e.coverage_pct}, {"explored_m2", e.explored_m2},
              {"scene_area_m2", e.scene_area_m2}, {"done", e.done},
              {"reason", e.reason},         {"coverage", curve}}
      .dump();
}

std::string services_message(const std::vector<ServiceState>& services, std::uint32_t policy_version) {
  json list = json::array();
  for (const ServiceState& s : services)
    list.push_back({{"service", s.service},
                    {"kind", s.kind},
                    {"state", s.state},
                    {"detail", s.detail},
                    {"pid", s.pid},
                    {"step", s.step},
                    {"restarts", s.restarts},
                    {"rejected", s.rejected}});
  return json{{"policy_version", policy_version}, {"services", list}}.dump();
}

std::string fleet_reply_message(const std::string& action, bool ok, const std::string& robot_id, const std::string& error) {
  return json{{"action", action}, {"ok", ok}, {"robot_id", robot_id}, {"error", error}}.dump();
}

void thin_append(std::vector<Point2>& path, Point2 p, double spacing) {
  if (!path.empty() && std::hypot(p.x - path.back().x, p.y - path.back().y) < spacing) return;
  path.push_back(p);
}

std::vector<std::pair<int, double>> thin_curve(const std::vector<std::pair<int, double>>& curve, std::size_t max_points) {
  if (curve.size() <= max_points || max_points < 2) return curve;
  std::vector<std::pair<int, double>> out;
  out.reserve(max_points);
  for (std::size_t k = 0; k + 1 < max_points; ++k) out.push_back(curve[k * (curve.size() - 1) / (max_points - 1)]);
  out.push_back(curve.back());
  return out;
}

}  // namespace comap::view
