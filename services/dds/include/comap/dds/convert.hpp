#pragma once
// Messages <-> comap's own types. Every from_msg checks what it reads (a NaN
// pose, an unknown action, a depth image whose size does not match its
// intrinsics, a robot id that is empty) and returns an error naming the
// field, never a half-converted value: the services count and log these and
// keep serving.

#include <string>
#include <vector>

#include "comap/core/action.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/map_codec.hpp"
#include "comap/core/pose2.hpp"
#include "comap/core/result.hpp"
#include "comap/msg/map.h"
#include "comap/msg/plan.h"
#include "comap/msg/sensor.h"
#include "comap/msg/sim.h"

namespace comap::dds {

msg::Pose2D to_msg(const Pose2& p);
msg::Point2D to_msg(const Point2& p);
msg::Action to_msg(Action a);

/// `what` names the message and field in the error, e.g. "state/pose from 'r1'".
Result<Pose2> from_msg(const msg::Pose2D& p, const std::string& what);
Result<Point2> from_msg(const msg::Point2D& p, const std::string& what);
Result<Action> from_msg(msg::Action a, const std::string& what);
Result<RobotId> robot_id_from_msg(const std::string& id, const std::string& what);

/// Depth in metres (already whole millimetres, see core/depth_mm.hpp) to the
/// wire's uint16 millimetres, and back.
std::vector<std::uint16_t> depth_to_msg(const std::vector<float>& metres);
/// Checks the size against the intrinsics.
Result<std::vector<float>> depth_from_msg(const msg::DepthFrame& frame);

msg::GridFrame to_msg(const GridGeometry& g);
Result<GridGeometry> from_msg(const msg::GridFrame& g, const std::string& what);

msg::MapPatch to_msg(const MapPatch& patch, std::uint32_t episode);
Result<MapPatch> from_msg(const msg::MapPatch& patch);
msg::MapSnapshot to_msg(const MapSnapshot& snapshot, std::uint32_t episode);
Result<MapSnapshot> from_msg(const msg::MapSnapshot& snapshot);

}  // namespace comap::dds
