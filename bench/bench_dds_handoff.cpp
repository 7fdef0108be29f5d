// The floor under every lockstep handoff: one message from one process to
// another and back, with comap::dds readers and writers and a reader that
// sleeps on a Waiter, as the services do. Prints the round trip (two
// handoffs) for a small message (a SimTick) and for a depth-frame-sized one.
//   bench_dds_handoff [--rounds N]
#include <CLI/CLI.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <string>
#include <chrono>
#include <thread>
#include <cstdio>
#include <vector>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"

namespace {

namespace dds = comap::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr const char* kPing = "bench/ping";
constexpr const char* kPong = "bench/pong";

/// The echo: takes each message from kPing and writes it back on kPong.
template <class PubSub>
int echo(std::uint32_t domain, int rounds) {
  dds::Participant p(domain, "bench_dds_handoff-echo");
  dds::Reader<PubSub> in(p, kPing, dds::topics::steps());
  dds::Writer<PubSub> out(p, kPong, dds::topics::steps());
  dds::Waiter waiter;
  waiter.add(in);
  for (int n = 0; n < rounds;) {
    while (auto m = in.take()) out.write(*m), ++n;
    waiter.wait(100ms);
  }
  out.wait_for_acknowledgments(2000ms);
  return 0;
}

template <class PubSub>
std::vector<double> ping(std::uint32_t domain, int rounds, typename PubSub::type message) {
  dds::Participant p(domain, "bench_dds_handoff");
  dds::Writer<PubSub> out(p, kPing, dds::topics::steps());
  dds::Reader<PubSub> in(p, kPong, dds::topics::steps());
  dds::Waiter waiter;
  waiter.add(in);
  while (out.matched_readers() < 1 || in.matched_writers() < 1) std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(200ms);
  std::vector<double> us;
  for (int i = 0; i < rounds; ++i) {
    const auto t0 = Clock::now();
    out.write(message);
    while (!in.take()) waiter.wait(100ms);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  return us;
}

template <class PubSub>
void run(const char* name, const char* label, int rounds, typename PubSub::type message) {
  auto lease = dds::DomainLease::acquire(1, 200);
  if (!lease) throw std::runtime_error("no free DDS domain in 1..200");
  // The echo is this program again, exec'd: a fork of a process that has
  // used Fast DDS (its threads are not copied) could not use it again.
  const std::string domain = std::to_string(lease->domain()), n = std::to_string(rounds);
  const pid_t child = fork();
  if (child == 0) {
    execl("/proc/self/exe", "bench_dds_handoff", "--echo", name, "--domain", domain.c_str(), "--rounds", n.c_str(),
          static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  std::vector<double> us = ping<PubSub>(lease->domain(), rounds, std::move(message));
  waitpid(child, nullptr, 0);
  std::sort(us.begin(), us.end());
  auto at = [&](double q) { return us[std::min(us.size() - 1, static_cast<std::size_t>(q * us.size()))]; };
  std::printf("| %s | %d | %.0f | %.0f | %.0f | %.0f |\n", label, rounds, at(0.5), at(0.5) / 2, at(0.9), at(0.99));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_dds_handoff: the round trip between two processes on the loopback profile"};
  int rounds = 2000;
  std::string echo_of;
  std::uint32_t domain = 0;
  app.add_option("--rounds", rounds)->check(CLI::PositiveNumber);
  app.add_option("--echo", echo_of, "(internal) be the echo for this message")->check(CLI::IsMember({"tick", "depth"}));
  app.add_option("--domain", domain, "(internal) the echo's domain");
  CLI11_PARSE(app, argc, argv);
  if (echo_of == "tick") return echo<comap::msg::SimTickPubSubType>(domain, rounds);
  if (echo_of == "depth") return echo<comap::msg::DepthFramePubSubType>(domain, rounds);
  std::printf("| message | rounds | round trip median us | one handoff us | p90 us | p99 us |\n|---|---|---|---|---|---|\n");
  comap::msg::SimTick tick;
  tick.robots_alive({"robot_0", "robot_1", "robot_2"});
  run<comap::msg::SimTickPubSubType>("tick", "SimTick, 3 robots", rounds, tick);
  comap::msg::DepthFrame frame;
  frame.robot_id("robot_0");
  frame.depth_mm(std::vector<std::uint16_t>(96 * 96, 1234));
  run<comap::msg::DepthFramePubSubType>("depth", "DepthFrame 96 x 96", rounds, frame);
  return 0;
}
