// A policy pushed to a running fleet: `comap up` in lockstep with the
// learned planner on gibson-large:1, and this process publishing models on
// train/policy, one after another (two model files in turn: the shipped one
// and seeded weights). For each push: the bytes, the time until the planner
// acknowledged the sample (reliable delivery of about a megabyte, in
// fragments), the time until its plan/status said it plans with it (loaded
// and swapped between two steps), and the steps the fleet went on meanwhile
// (it never waits for a policy).
//   bench_policy_push [--pushes N] [--profile deploy/profiles/shm.xml]
#include <CLI/CLI.hpp>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include "comap/dds/domain_lease.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/neural/model_file.hpp"
#include "services.hpp"
#include "../tests/file_contents.hpp"

namespace comap {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
namespace t = dds::topics;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

using testing::read_bytes;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

int run(int argc, char** argv) {
  int pushes = 10;
  std::string profile;
  CLI::App app{"bench_policy_push: policies pushed to a running fleet"};
  app.add_option("--pushes", pushes, "policies to push, one after another")->check(CLI::Range(1, 1000));
  app.add_option("--profile", profile, "Fast DDS XML profile for every process (default: the loopback profile)");
  CLI11_PARSE(app, argc, argv);

  const fs::path dir = fs::temp_directory_path() / ("bench_policy_push_" + std::to_string(getpid()));
  fs::create_directories(dir);
  torch::manual_seed(3);
  neural::save_actor(neural::Actor{}, dir / "seeded.pt");
  const std::vector<std::vector<std::uint8_t>> models = {read_bytes(COMAP_SOURCE_MODELS_DIR "/neuralcomapping.pt"),
                                                         read_bytes(dir / "seeded.pt")};

  auto lease = dds::DomainLease::acquire(1, 200);
  if (!lease) {
    std::fprintf(stderr, "bench_policy_push: every DDS domain in 1..200 is held\n");
    return 1;
  }
  dds::Participant participant(lease->domain(), "bench_policy_push", profile);
  dds::Writer<msg::PolicyUpdatePubSubType> writer(participant, t::kPolicy, t::policy());
  dds::Reader<msg::PlannerStatusPubSubType> statuses(participant, t::kPlannerStatus, t::steps());
  std::vector<std::string> args = {"up",        "--domain",   std::to_string(lease->domain()), "--out", (dir / "up").string(),
                                   "--mode",    "lockstep",   "--episodes", "1", "--no-restart", "--scene", "gibson-large:1",
                                   "--planner", "neural",     "--seed", "1", "--max-steps", "10000", "--log-level", "warn"};
  if (!profile.empty()) args.insert(args.end(), {"--profile", profile});
  cli::ChildProcess up("comap up", std::string(COMAP_BIN_DIR) + "/comap", args, (dir / "up.log").string());

  std::uint32_t step = 0, version = 0;
  auto poll = [&] {
    while (auto s = statuses.take()) step = s->step(), version = s->policy_version();
  };
  const auto started = Clock::now();
  while (step < 5 && up.running() && Clock::now() - started < 60s) poll(), std::this_thread::sleep_for(1ms);
  if (step < 5) {
    std::fprintf(stderr, "bench_policy_push: the fleet did not start (log: %s)\n", (dir / "up.log").c_str());
    return 1;
  }

  std::printf("| push | bytes | acknowledged (ms) | in use (ms) | steps meanwhile |\n|---|---|---|---|---|\n");
  std::vector<double> acks, uses;
  for (int k = 1; k <= pushes && up.running(); ++k) {
    msg::PolicyUpdate p;
    p.version(static_cast<std::uint32_t>(k));
    p.architecture(neural::ActorConfig{}.architecture());
    p.model(models[static_cast<std::size_t>(k) % 2]);
    p.origin("bench_policy_push");
    poll();
    const std::uint32_t step0 = step;
    const auto t0 = Clock::now();
    writer.write(p);
    writer.wait_for_acknowledgments(10000ms);
    const double ack = ms_since(t0);
    while (version < static_cast<std::uint32_t>(k) && up.running() && ms_since(t0) < 10000) poll();
    const double use = ms_since(t0);
    if (version < static_cast<std::uint32_t>(k)) break;
    acks.push_back(ack), uses.push_back(use);
    std::printf("| %d | %zu | %.1f | %.1f | %u |\n", k, p.model().size(), ack, use, step - step0);
  }
  std::printf("\n%zu pushes: median %.1f ms to acknowledge, %.1f ms until the planner plans with it%s\n", uses.size(),
              median(acks), median(uses), profile.empty() ? " (loopback UDP profile)" : "");
  up.stop(10000ms);
  fs::remove_all(dir);
  return uses.size() == static_cast<std::size_t>(pushes) ? 0 : 1;
}

}  // namespace
}  // namespace comap

int main(int argc, char** argv) { return comap::run(argc, argv); }
