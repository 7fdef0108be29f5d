#include "comap/dds/convert.hpp"

#include <algorithm>
#include <cmath>

#include "comap/core/depth_mm.hpp"

namespace comap::dds {

msg::Pose2D to_msg(const Pose2& p) {
  msg::Pose2D m;
  m.x(p.x);
  m.y(p.y);
  m.theta(p.theta);
  return m;
}

msg::Point2D to_msg(const Point2& p) {
  msg::Point2D m;
  m.x(p.x);
  m.y(p.y);
  return m;
}

msg::Action to_msg(Action a) {
  switch (a) {
    case Action::kStop: return msg::ACTION_STOP;
    case Action::kMoveForward: return msg::ACTION_MOVE_FORWARD;
    case Action::kTurnLeft: return msg::ACTION_TURN_LEFT;
    case Action::kTurnRight: return msg::ACTION_TURN_RIGHT;
  }
  return msg::ACTION_STOP;
}

Result<Pose2> from_msg(const msg::Pose2D& p, const std::string& what) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.theta()))
    return make_error(ErrorCode::kInvalidArgument, what + ": pose (" + std::to_string(p.x()) + ", " +
                                                       std::to_string(p.y()) + ", " + std::to_string(p.theta()) +
                                                       ") is not finite");
  return Pose2(p.x(), p.y(), p.theta());
}

Result<Point2> from_msg(const msg::Point2D& p, const std::string& what) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
    return make_error(ErrorCode::kInvalidArgument, what + ": point is not finite");
  return Point2{p.x(), p.y()};
}

Result<Action> from_msg(msg::Action a, const std::string& what) {
  switch (a) {
    case msg::ACTION_STOP: return Action::kStop;
    case msg::ACTION_MOVE_FORWARD: return Action::kMoveForward;
    case msg::ACTION_TURN_LEFT: return Action::kTurnLeft;
    case msg::ACTION_TURN_RIGHT: return Action::kTurnRight;
  }
  return make_error(ErrorCode::kInvalidArgument,
                    what + ": unknown action " + std::to_string(static_cast<std::uint32_t>(a)));
}

Result<RobotId> robot_id_from_msg(const std::string& id, const std::string& what) { return make_robot_id(id, what); }

std::vector<std::uint16_t> depth_to_msg(const std::vector<float>& metres) {
  std::vector<std::uint16_t> mm(metres.size());
  std::transform(metres.begin(), metres.end(), mm.begin(), depth_to_mm);
  return mm;
}

Result<std::vector<float>> depth_from_msg(const msg::DepthFrame& f) {
  const auto& k = f.intrinsics();
  const std::size_t expected = static_cast<std::size_t>(k.width()) * k.height();
  if (expected == 0 || f.depth_mm().size() != expected)
    return make_error(ErrorCode::kInvalidArgument, "sensor/depth from '" + f.robot_id() + "' step " +
                                                       std::to_string(f.step()) + ": " +
                                                       std::to_string(f.depth_mm().size()) + " depth values for a " +
                                                       std::to_string(k.width()) + " x " + std::to_string(k.height()) +
                                                       " image");
  std::vector<float> metres(expected);
  const std::uint16_t* mm = f.depth_mm().data();  // hoisted: the loop vectorises
  for (std::size_t i = 0; i < expected; ++i) metres[i] = depth_from_mm(mm[i]);
  return metres;
}

msg::GridFrame to_msg(const GridGeometry& g) {
  msg::GridFrame m;
  m.width(static_cast<std::uint16_t>(g.width));
  m.height(static_cast<std::uint16_t>(g.height));
  m.resolution(g.resolution);
  m.origin(to_msg(g.origin));
  return m;
}

Result<GridGeometry> from_msg(const msg::GridFrame& m, const std::string& what) {
  if (m.width() == 0 || m.height() == 0 || !std::isfinite(m.resolution()) || m.resolution() <= 0)
    return make_error(ErrorCode::kInvalidArgument, what + ": empty grid or bad resolution");
  auto origin = from_msg(m.origin(), what);
  if (!origin) return origin.error();
  GridGeometry g;
  g.width = m.width();
  g.height = m.height();
  g.resolution = m.resolution();
  g.origin = *origin;
  return g;
}

msg::MapPatch to_msg(const MapPatch& patch, std::uint32_t episode) {
  msg::MapPatch m;
  m.episode(episode);
  m.step(static_cast<std::uint32_t>(patch.step));
  m.version(patch.version);
  m.tile_size(static_cast<std::uint16_t>(patch.tile_size));
  m.encoding(kMapEncoding);
  m.tiles().reserve(patch.tiles.size());
  for (const EncodedTile& t : patch.tiles) {
    msg::MapTile tile;
    tile.tile_x(static_cast<std::uint16_t>(t.tile.x));
    tile.tile_y(static_cast<std::uint16_t>(t.tile.y));
    tile.data(t.bytes);
    m.tiles().push_back(std::move(tile));
  }
  return m;
}

Result<MapPatch> from_msg(const msg::MapPatch& m) {
  if (m.encoding() != kMapEncoding)
    return make_error(ErrorCode::kInvalidArgument, "map/updates version " + std::to_string(m.version()) +
                                                       ": unknown encoding '" + m.encoding() + "'");
  if (m.tile_size() == 0)
    return make_error(ErrorCode::kInvalidArgument, "map/updates version " + std::to_string(m.version()) + ": tile size 0");
  MapPatch p;
  p.step = static_cast<int>(m.step());
  p.version = m.version();
  p.tile_size = m.tile_size();
  for (const msg::MapTile& t : m.tiles()) p.tiles.push_back({{t.tile_x(), t.tile_y()}, t.data()});
  return p;
}

msg::MapSnapshot to_msg(const MapSnapshot& s, std::uint32_t episode) {
  msg::MapSnapshot m;
  m.episode(episode);
  m.step(static_cast<std::uint32_t>(s.step));
  m.version(s.version);
  m.frame(to_msg(s.geometry));
  m.encoding(kMapEncoding);
  m.data(s.bytes);
  return m;
}

Result<MapSnapshot> from_msg(const msg::MapSnapshot& m) {
  const std::string what = "map/snapshot version " + std::to_string(m.version());
  if (m.encoding() != kMapEncoding)
    return make_error(ErrorCode::kInvalidArgument, what + ": unknown encoding '" + m.encoding() + "'");
  auto geometry = from_msg(m.frame(), what);
  if (!geometry) return geometry.error();
  MapSnapshot s;
  s.step = static_cast<int>(m.step());
  s.version = m.version();
  s.geometry = *geometry;
  s.bytes = m.data();
  return s;
}

}  // namespace comap::dds
