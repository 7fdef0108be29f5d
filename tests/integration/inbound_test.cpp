// dds/inbound.hpp: each message type a service reads, well formed and bent
// out of shape field by field; the reasons they are counted under; a key too
// long for fastddsgen's key buffer refused instead of thrown.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/inbound.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"

namespace comap {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

/// The reason `m` is refused for, or "" when it is taken.
template <class M>
std::string refused(const M& m) {
  auto r = dds::check(m);
  return r ? r->reason : "";
}

msg::CameraIntrinsics camera() {
  msg::CameraIntrinsics k;
  k.width(4), k.height(3), k.fx(2), k.fy(2), k.cx(2), k.cy(1.5), k.max_range_m(3.2), k.mount_height_m(0.5);
  return k;
}

msg::DepthFrame frame() {
  msg::DepthFrame f;
  f.robot_id("robot_0");
  f.intrinsics(camera());
  f.depth_mm().assign(12, 1000);
  return f;
}

TEST(Inbound, DepthFramesAreCheckedFieldByField) {
  EXPECT_EQ(refused(frame()), "");
  auto f = frame();
  f.robot_id("");
  EXPECT_EQ(refused(f), dds::reason::kBadId);
  f = frame(), f.robot_id(std::string(300, 'r'));
  EXPECT_EQ(refused(f), dds::reason::kTooLong);
  f = frame(), f.pose().x(kNaN);
  EXPECT_EQ(refused(f), dds::reason::kNotFinite);
  f = frame(), f.pose().theta(kInf);
  EXPECT_EQ(refused(f), dds::reason::kNotFinite);
  f = frame(), f.pose().y(1e9);
  EXPECT_EQ(refused(f), dds::reason::kOutOfRange);
  f = frame(), f.depth_mm().resize(11);
  EXPECT_EQ(refused(f), dds::reason::kBadSize);
  f = frame(), f.intrinsics().fx(0);
  EXPECT_EQ(refused(f), dds::reason::kOutOfRange);
  f = frame(), f.intrinsics().width(0), f.depth_mm().clear();
  EXPECT_EQ(refused(f), dds::reason::kOutOfRange);
  f = frame(), f.intrinsics().mount_height_m(kNaN);
  EXPECT_EQ(refused(f), dds::reason::kNotFinite);
  f = frame(), f.depth_mm().resize(11);
  auto r = dds::check(f);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->message, "sensor/depth from 'robot_0' step 0: 11 depth values for a 4 x 3 image");
}

TEST(Inbound, ClockEpisodeActionsAndStatusAreChecked) {
  msg::SimTick tick;
  tick.robots_alive({"robot_0", "robot_1"});
  EXPECT_EQ(refused(tick), "");
  tick.robots_alive().push_back("no way");
  EXPECT_EQ(refused(tick), dds::reason::kBadId);
  tick.robots_alive().assign(dds::kMaxFleetSize + 1, "r");
  EXPECT_EQ(refused(tick), dds::reason::kTooLong);

  msg::EpisodeStatus e;
  e.scene("gibson-small:1");
  e.map_frame().width(480), e.map_frame().height(480), e.map_frame().resolution(0.1);
  EXPECT_EQ(refused(e), "");
  e.scene(std::string(1000, 's'));
  EXPECT_EQ(refused(e), dds::reason::kTooLong);
  e.scene("x"), e.map_frame().resolution(0);
  EXPECT_EQ(refused(e), dds::reason::kOutOfRange);
  e.map_frame().resolution(0.1), e.map_frame().width(4000);  // past the largest map
  EXPECT_EQ(refused(e), dds::reason::kOutOfRange);
  e.map_frame().width(480);
  e.map_frame().resolution(0.1), e.coverage_pct(kNaN);
  EXPECT_EQ(refused(e), dds::reason::kNotFinite);
  e.coverage_pct(150);
  EXPECT_EQ(refused(e), dds::reason::kOutOfRange);

  msg::ActionCommand a;
  a.robot_id("robot_0");
  a.action(msg::ACTION_TURN_LEFT);
  EXPECT_EQ(refused(a), "");
  a.action(static_cast<msg::Action>(42));
  EXPECT_EQ(refused(a), dds::reason::kBadEnum);
  EXPECT_NE(dds::check(a)->message.find("unknown action 42"), std::string::npos);

  msg::PlannerStatus s;
  EXPECT_EQ(refused(s), "");
  s.plan_ms_total(-1);
  EXPECT_EQ(refused(s), dds::reason::kOutOfRange);
  s.plan_ms_total(0), s.reason(std::string(257, 'r'));
  EXPECT_EQ(refused(s), dds::reason::kTooLong);
}

TEST(Inbound, APolicyNeedsAVersionAndAModelOfBoundedSize) {
  msg::PolicyUpdate p;
  p.version(1);
  p.architecture("an architecture");
  p.model().assign(1000, 0);
  EXPECT_EQ(refused(p), "");
  p.version(0);  // a model file's own
  EXPECT_EQ(refused(p), dds::reason::kOutOfRange);
  p.version(1), p.model().clear();
  EXPECT_EQ(refused(p), dds::reason::kBadSize);
  p.model().assign(dds::kMaxPolicyBytes + 1, 0);
  EXPECT_EQ(refused(p), dds::reason::kTooLong);
  p.model().assign(10, 0), p.origin(std::string(300, 'o'));
  EXPECT_EQ(refused(p), dds::reason::kTooLong);
}

TEST(Inbound, MapsRequestsAndAnnouncementsAreChecked) {
  msg::MapPatch p;
  p.tile_size(32);
  p.encoding("rle2");
  msg::MapTile tile;
  tile.data().assign(100, 0);
  p.tiles().push_back(tile);
  EXPECT_EQ(refused(p), "");
  p.tile_size(0);
  EXPECT_EQ(refused(p), dds::reason::kOutOfRange);
  p.tile_size(2);  // 4 cells: 100 bytes cannot be them
  EXPECT_EQ(refused(p), dds::reason::kTooLong);

  msg::MapSnapshot snap;
  snap.frame().width(10), snap.frame().height(10), snap.frame().resolution(0.1);
  snap.data().assign(20, 0);
  EXPECT_EQ(refused(snap), "");
  snap.frame().origin().x(kNaN);
  EXPECT_EQ(refused(snap), dds::reason::kNotFinite);
  snap.frame().origin().x(0), snap.data().assign(1000, 0);
  EXPECT_EQ(refused(snap), dds::reason::kTooLong);

  msg::SpawnRequest spawn;
  spawn.request_id("q1");
  EXPECT_EQ(refused(spawn), "");  // no id: the simulator names it
  spawn.robot_id(std::string(300, 'x'));
  EXPECT_EQ(refused(spawn), dds::reason::kTooLong);
  spawn.robot_id("ok"), spawn.near_robot_id("no such\tname");
  EXPECT_EQ(refused(spawn), dds::reason::kBadId);
  spawn.near_robot_id(""), spawn.has_pose(true), spawn.pose().x(kInf);
  EXPECT_EQ(refused(spawn), dds::reason::kNotFinite);
  spawn.pose().x(0), spawn.request_id(std::string(5000, 'q'));
  EXPECT_EQ(refused(spawn), dds::reason::kTooLong);

  msg::RemoveRequest remove;
  remove.request_id("q2");
  EXPECT_EQ(refused(remove), dds::reason::kBadId);  // the robot to remove must be named
  remove.robot_id("robot_1");
  EXPECT_EQ(refused(remove), "");

  msg::MapResyncRequest resync;
  resync.requester(std::string(100000, 'r'));
  EXPECT_EQ(refused(resync), dds::reason::kTooLong);
}

TEST(Inbound, RejectionsAreCountedByReason) {
  dds::Rejections r;
  for (int i = 0; i < 1000; ++i) r.reject(dds::reason::kStale, "old", "sender-a");
  r.reject(dds::reason::kBadId, "bad", "sender-b");
  r.reject(dds::Rejection{dds::reason::kBadId, "bad"}, "sender-c");
  EXPECT_EQ(r.count(), 1002u);
  EXPECT_EQ(r.count(dds::reason::kStale), 1000u);
  EXPECT_EQ(r.count(dds::reason::kBadId), 2u);
  EXPECT_EQ(r.count(dds::reason::kFuture), 0u);
  EXPECT_EQ(r.by_reason().size(), 2u);
}

// fastddsgen sizes a key buffer for 255-character strings and its getKey
// throws past it: from a writer's write that ended the simulator. KeySafe
// refuses the key instead, and a writer refuses such a sample.
TEST(Inbound, AKeyTooLongForItsBufferIsRefusedNotThrown) {
  dds::KeySafe<msg::RobotInfoPubSubType> type;
  msg::RobotInfo info;
  eprosima::fastrtps::rtps::InstanceHandle_t handle;
  info.robot_id("robot_0");
  EXPECT_TRUE(type.getKey(&info, &handle));
  info.robot_id(std::string(300, 'x'));
  EXPECT_FALSE(type.getKey(&info, &handle));

  auto lease = dds::DomainLease::acquire(1, 200);
  ASSERT_TRUE(lease.has_value());
  dds::Participant p(lease->domain(), "inbound_test");
  dds::Writer<msg::RobotInfoPubSubType> w(p, dds::topics::kRobots, dds::topics::presence());
  EXPECT_FALSE(w.write(info));
  info.robot_id("robot_1");
  EXPECT_TRUE(w.write(info));
}

}  // namespace
}  // namespace comap
