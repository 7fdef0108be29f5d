#pragma once
// The samples the smoke writer sends and the test expects, field by field.

#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"

namespace comap::testing {

inline msg::RobotInfo smoke_robot_info() {
  msg::RobotInfo m;
  m.robot_id("robot_7");
  m.source("sim");
  m.body().radius_m(0.18);
  m.body().height_m(0.5);
  m.camera().width(96);
  m.camera().height(64);
  m.camera().fx(48.0);
  m.camera().fy(47.5);
  m.camera().cx(47.5);
  m.camera().cy(31.5);
  m.camera().max_range_m(10.0);
  m.camera().mount_height_m(0.5);
  m.state(msg::ROBOT_ACTIVE);
  return m;
}

inline msg::DepthFrame smoke_depth_frame() {
  msg::DepthFrame m;
  m.robot_id("robot_7");
  m.episode(3);
  m.step(1234);
  m.pose().x(1.25);
  m.pose().y(-2.5);
  m.pose().theta(0.75);
  m.intrinsics() = smoke_robot_info().camera();
  std::vector<uint16_t> depth(96 * 64);
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<uint16_t>((i * 37) % 10000);
  m.depth_mm(depth);
  return m;
}

}  // namespace comap::testing
