// dds::FleetRoster on the loopback, in one process: a robot announced by
// another participant joins, leaves when disposed, and is lost when its
// writer goes away without a word; dds::DomainLease hands a domain out once.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/roster.hpp"
#include "comap/dds/topics.hpp"

namespace comap {
namespace {

using namespace std::chrono_literals;
namespace t = dds::topics;

msg::RobotInfo robot(const std::string& id) {
  msg::RobotInfo info;
  info.robot_id(id);
  info.source("test");
  return info;
}

/// Polls the roster until `n` events came or `timeout` passed.
std::vector<dds::FleetRoster::Event> events(dds::FleetRoster& roster, std::size_t n,
                                            std::chrono::milliseconds timeout = 10s) {
  std::vector<dds::FleetRoster::Event> all;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (all.size() < n && std::chrono::steady_clock::now() < deadline) {
    for (auto& e : roster.poll()) all.push_back(std::move(e));
    std::this_thread::sleep_for(10ms);
  }
  return all;
}

TEST(DomainLease, HandsEachDomainOutOnce) {
  auto first = dds::DomainLease::acquire(233, 233);
  ASSERT_TRUE(first.has_value()) << "domain 233 held by another process";
  EXPECT_EQ(first->domain(), 233u);
  EXPECT_FALSE(dds::DomainLease::acquire(233, 233).has_value());
  first.reset();
  EXPECT_TRUE(dds::DomainLease::acquire(233, 233).has_value());
}

TEST(FleetRoster, RobotsJoinLeaveAndAreLostWithTheirWriter) {
  auto lease = dds::DomainLease::acquire(1, 200);
  ASSERT_TRUE(lease.has_value());
  dds::Participant services(lease->domain(), "roster_test");
  dds::FleetRoster roster(services);
  {
    dds::Participant robots(lease->domain(), "roster_test_robots");
    dds::Writer<msg::RobotInfoPubSubType> w(robots, t::kRobots, t::presence());
    w.write(robot("a"));
    w.write(robot("b"));
    auto joined = events(roster, 2);
    ASSERT_EQ(joined.size(), 2u);
    EXPECT_EQ(joined[0].kind, dds::FleetRoster::Event::Kind::kJoined);
    EXPECT_EQ(joined[0].info.source(), "test");
    EXPECT_EQ(roster.alive().size(), 2u);

    w.dispose(robot("a"));
    auto left = events(roster, 1);
    ASSERT_EQ(left.size(), 1u);
    EXPECT_EQ(left[0].kind, dds::FleetRoster::Event::Kind::kLeft);
    EXPECT_EQ(left[0].id, RobotId("a"));
    w.write(robot("b"));  // an update of a robot already in: no event
    EXPECT_TRUE(events(roster, 1, 300ms).empty());
    EXPECT_EQ(roster.alive().size(), 1u);
  }  // the writer is gone without disposing "b"
  auto lost = events(roster, 1);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].kind, dds::FleetRoster::Event::Kind::kLost);
  EXPECT_EQ(lost[0].id, RobotId("b"));
  EXPECT_TRUE(roster.alive().empty());
}

// A second writer announcing an id already in the fleet (comap-robot --id
// robot_0 beside the simulator's robot_0) is refused: the robot stays its
// first writer's, and neither the claimant's disposal nor its end removes it.
TEST(FleetRoster, ASecondWritersClaimOnAnIdIsRefusedAndCannotRemoveTheRobot) {
  auto lease = dds::DomainLease::acquire(1, 200);
  ASSERT_TRUE(lease.has_value());
  dds::Participant services(lease->domain(), "roster_test");
  dds::FleetRoster roster(services);
  dds::Rejections rejected;
  auto poll = [&](std::chrono::milliseconds timeout) {
    std::vector<dds::FleetRoster::Event> all;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      for (auto& e : roster.poll(&rejected)) all.push_back(std::move(e));
      std::this_thread::sleep_for(10ms);
    }
    return all;
  };
  dds::Participant sim(lease->domain(), "roster_test_sim");
  dds::Writer<msg::RobotInfoPubSubType> owner(sim, t::kRobots, t::presence());
  owner.write(robot("robot_0"));
  ASSERT_EQ(events(roster, 1).size(), 1u);
  {
    dds::Participant impostor(lease->domain(), "roster_test_impostor");
    dds::Writer<msg::RobotInfoPubSubType> claim(impostor, t::kRobots, t::presence());
    ASSERT_TRUE(claim.wait_for_readers(1, 10s));
    claim.write(robot("robot_0"));
    auto claimed = poll(1500ms);
    ASSERT_EQ(claimed.size(), 1u);
    EXPECT_EQ(claimed[0].kind, dds::FleetRoster::Event::Kind::kClaimed);
    EXPECT_EQ(rejected.count(dds::reason::kRefused), 1u);
    claim.dispose(robot("robot_0"));
    EXPECT_TRUE(poll(1500ms).empty());
    EXPECT_EQ(rejected.count(dds::reason::kRefused), 2u);
  }  // the claimant's participant is gone
  EXPECT_TRUE(poll(4000ms).empty());
  ASSERT_EQ(roster.alive().count(RobotId("robot_0")), 1u);
}

TEST(FleetRoster, MalformedAnnouncementsAreCountedByReason) {
  auto lease = dds::DomainLease::acquire(1, 200);
  ASSERT_TRUE(lease.has_value());
  dds::Participant services(lease->domain(), "roster_test");
  dds::FleetRoster roster(services);
  dds::Rejections rejected;
  dds::Participant other(lease->domain(), "roster_test_other");
  dds::Writer<msg::RobotInfoPubSubType> w(other, t::kRobots, t::presence());
  ASSERT_TRUE(w.wait_for_readers(1, 10s));
  w.write(robot("bad id"));
  msg::RobotInfo nan_body = robot("r1");
  nan_body.body().radius_m(std::nan(""));
  w.write(nan_body);
  msg::RobotInfo bad_state = robot("r2");
  bad_state.state(static_cast<msg::RobotState>(7));
  w.write(bad_state);
  w.write(robot(std::string(200, 'z')));  // past the id rule, inside what a DDS key may hold
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (rejected.count() < 4 && std::chrono::steady_clock::now() < deadline) {
    EXPECT_TRUE(roster.poll(&rejected).empty());
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(rejected.count(dds::reason::kBadId), 1u);
  EXPECT_EQ(rejected.count(dds::reason::kNotFinite), 1u);
  EXPECT_EQ(rejected.count(dds::reason::kBadEnum), 1u);
  EXPECT_EQ(rejected.count(dds::reason::kTooLong), 1u);
  EXPECT_TRUE(roster.alive().empty());
}

}  // namespace
}  // namespace comap
