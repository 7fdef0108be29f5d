// Two processes on the DDS loopback: a child process writes a keyed RobotInfo
// and a DepthFrame; this process reads them back and compares every field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <string>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/planPubSubTypes.h"
#include "idl_smoke_samples.hpp"

namespace comap {
namespace {

using namespace std::chrono_literals;

/// A domain id no other test holds, so parallel tests never cross-talk.
dds::DomainLease lease_domain() {
  auto lease = dds::DomainLease::acquire(1, 200);
  if (!lease) throw std::runtime_error("every DDS domain in 1..200 is held by another test");
  return std::move(*lease);
}

pid_t spawn_writer(std::uint32_t domain) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string arg = std::to_string(domain);
    execl(COMAP_SMOKE_WRITER, COMAP_SMOKE_WRITER, arg.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int wait_exit_code(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void expect_same_intrinsics(const msg::CameraIntrinsics& a, const msg::CameraIntrinsics& b) {
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  EXPECT_EQ(a.fx(), b.fx());
  EXPECT_EQ(a.fy(), b.fy());
  EXPECT_EQ(a.cx(), b.cx());
  EXPECT_EQ(a.cy(), b.cy());
  EXPECT_EQ(a.max_range_m(), b.max_range_m());
  EXPECT_EQ(a.mount_height_m(), b.mount_height_m());
}

TEST(IdlLoopback, ASecondProcessReadsBackEveryField) {
  const dds::DomainLease lease = lease_domain();
  const std::uint32_t domain = lease.domain();
  SCOPED_TRACE("DDS domain " + std::to_string(domain));
  const pid_t writer = spawn_writer(domain);
  ASSERT_GT(writer, 0);

  {
    dds::Participant participant(domain, "idl_loopback_test");
    dds::Reader<msg::RobotInfoPubSubType> robots(participant, dds::topics::kRobots, {dds::Durability::kState});
    dds::Reader<msg::DepthFramePubSubType> depth(participant, dds::topics::kDepth);

    const auto info = robots.take(30s);
    const auto frame = depth.take(30s);
    ASSERT_TRUE(info.has_value()) << "no RobotInfo within 30 s";
    ASSERT_TRUE(frame.has_value()) << "no DepthFrame within 30 s";

    const msg::RobotInfo want_info = testing::smoke_robot_info();
    EXPECT_EQ(info->robot_id(), want_info.robot_id());
    EXPECT_EQ(info->source(), want_info.source());
    EXPECT_EQ(info->body().radius_m(), want_info.body().radius_m());
    EXPECT_EQ(info->body().height_m(), want_info.body().height_m());
    expect_same_intrinsics(info->camera(), want_info.camera());
    EXPECT_EQ(info->state(), want_info.state());

    const msg::DepthFrame want_frame = testing::smoke_depth_frame();
    EXPECT_EQ(frame->robot_id(), want_frame.robot_id());
    EXPECT_EQ(frame->episode(), want_frame.episode());
    EXPECT_EQ(frame->step(), want_frame.step());
    EXPECT_EQ(frame->pose().x(), want_frame.pose().x());
    EXPECT_EQ(frame->pose().y(), want_frame.pose().y());
    EXPECT_EQ(frame->pose().theta(), want_frame.pose().theta());
    expect_same_intrinsics(frame->intrinsics(), want_frame.intrinsics());
    EXPECT_EQ(frame->depth_mm(), want_frame.depth_mm());
  }  // leaving the domain tells the writer it may exit

  EXPECT_EQ(wait_exit_code(writer), 0);
}

TEST(Participant, AMissingProfileIsNamedNotIgnored) {
  try {
    dds::Participant p(lease_domain().domain(), "t", "/nonexistent/profile.xml");
    FAIL() << "a missing profile must not fall back to Fast DDS defaults";
  } catch (const Exception& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'/nonexistent/profile.xml'"));
  }
}

// The per-robot topics' partitions (topics.hpp): a robot's writer is heard
// in its own partition and in every robot's pattern, not in another
// robot's nor in the default partition; the sample picks its writer.
TEST(Participant, ARobotsSamplesStayInItsPartition) {
  namespace t = dds::topics;
  const dds::DomainLease lease = lease_domain();
  dds::Participant planner(lease.domain(), "planner");
  dds::Participant others(lease.domain(), "readers");
  using Actions = msg::ActionCommandPubSubType;
  dds::Reader<Actions> own(others, t::kActions, t::in(t::steps(), t::robot_partition("a")));
  dds::Reader<Actions> every(others, t::kActions, t::in(t::steps(), t::kEveryRobot));
  dds::Reader<Actions> other(others, t::kActions, t::in(t::steps(), t::robot_partition("b")));
  dds::Reader<Actions> plain(others, t::kActions, t::steps());
  t::RobotWriters<Actions> writers(planner, t::kActions, t::steps());
  msg::ActionCommand a;
  a.robot_id("a");
  a.step(7);
  ASSERT_TRUE(writers.write(a));
  const auto heard = own.take(5s);
  ASSERT_TRUE(heard.has_value()) << "robot a's reader heard nothing in its partition";
  EXPECT_EQ(heard->step(), 7u);
  EXPECT_TRUE(every.take(5s).has_value()) << "the reader of every robot's heard nothing";
  EXPECT_FALSE(other.take(500ms).has_value()) << "robot b's partition heard robot a's action";
  EXPECT_FALSE(plain.take().has_value()) << "the default partition heard robot a's action";
  EXPECT_EQ(other.matched_writers(), 0);
  EXPECT_EQ(plain.matched_writers(), 0);

  // A robot gone: its writer goes with keep_only, and a reader of its
  // partition matches nothing any more.
  writers.keep_only({"b"});
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (own.matched_writers() > 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(own.matched_writers(), 0);
}

TEST(Participant, RefusesDomainIdsPastTheRtpsPortRange) {
  EXPECT_THROW(dds::Participant(233, "t", COMAP_LOOPBACK_PROFILE), Exception);
}

}  // namespace
}  // namespace comap
