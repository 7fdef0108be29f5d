// The writing half of the IDL loopback smoke test: joins the domain given on
// the command line, publishes one RobotInfo and one DepthFrame, and stays
// until its reader has acknowledged both and left (or 30 s pass).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "idl_smoke_samples.hpp"

int main(int argc, char** argv) {
  using namespace std::chrono_literals;
  if (argc != 2) {
    std::fprintf(stderr, "usage: idl_smoke_writer DOMAIN_ID\n");
    return 2;
  }
  try {
    comap::dds::Participant participant(static_cast<std::uint32_t>(std::atoi(argv[1])), "idl_smoke_writer");
    const comap::dds::EndpointQos state{comap::dds::Durability::kState};
    comap::dds::Writer<comap::msg::RobotInfoPubSubType> robots(participant, comap::dds::topics::kRobots, state);
    comap::dds::Writer<comap::msg::DepthFramePubSubType> depth(participant, comap::dds::topics::kDepth);

    if (!robots.wait_for_readers(1, 30s) || !depth.wait_for_readers(1, 30s)) {
      std::fprintf(stderr, "idl_smoke_writer: no reader matched within 30 s\n");
      return 1;
    }
    if (!robots.write(comap::testing::smoke_robot_info()) || !depth.write(comap::testing::smoke_depth_frame())) {
      std::fprintf(stderr, "idl_smoke_writer: write failed\n");
      return 1;
    }
    if (!robots.wait_for_acknowledgments(30000ms) || !depth.wait_for_acknowledgments(30000ms)) {
      std::fprintf(stderr, "idl_smoke_writer: samples not acknowledged within 30 s\n");
      return 1;
    }
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (robots.matched_readers() > 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "idl_smoke_writer: %s\n", e.what());
    return 1;
  }
}
