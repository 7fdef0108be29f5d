// The training service's throughput: the same training run (config, seeds,
// updates) by the in-process trainer and by comap-trainer with 2 comap-rollout
// workers over DDS (the programs from build/bin, the loopback profile), in
// turn, `repeats` times. Prints decisions (samples) and environment steps per
// second of each, their ratio, and what a round sends: the policy to every
// worker and the deflated episodes back.
//
// Both runs compute the same weights (training_service_test); what differs is
// where the rounds run: in process, 4 episodes side by side on one
// environment pool; over DDS, 2 processes with 2 episodes each, their
// libtorch on one thread each, plus the transfers.
//
//   build/bench/bench_training [updates=3] [repeats=2] [max_steps=300] [profile=deploy/profiles/loopback.xml]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "comap/training/trainer.hpp"
#include "services.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

struct Run {
  double wall_s{0};           // the updates' rollout + update time, summed
  long long decisions{0}, env_steps{0};
  long long experience_bytes{0}, policy_bytes{0};
};

std::string read_text(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Sums of log.csv's decisions, env_steps, rollout_s and update_s.
Run from_log(const fs::path& csv) {
  std::istringstream in(read_text(csv));
  std::string line;
  std::getline(in, line);
  Run r;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream row(line);
    for (std::string x; std::getline(row, x, ',');) f.push_back(x);
    if (f.size() < 20) continue;
    r.decisions += std::stoll(f[2]);
    r.env_steps += std::stoll(f[3]);
    r.wall_s += std::stod(f[15]) + std::stod(f[18]);
  }
  return r;
}

long long sum_of(const std::string& text, const std::regex& pattern) {
  long long total = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), pattern); it != std::sregex_iterator(); ++it)
    total += std::stoll((*it)[1]);
  return total;
}

comap::Config config_of(int updates, int max_steps) {
  comap::Config c;
  c.seed = 11;
  c.training.updates = updates;
  c.training.max_steps = max_steps;
  c.training.checkpoint_every = 1000;
  return c;
}

Run in_process(const fs::path& dir, const comap::Config& c) {
  comap::training::TrainerOptions o;
  o.config = c;
  o.run_dir = dir;
  comap::training::Trainer::start(o)->run();
  return from_log(dir / "log.csv");
}

Run over_dds(const fs::path& dir, const comap::Config& c, std::uint32_t domain, const std::string& profile) {
  namespace cli = comap::cli;
  fs::create_directories(dir / "logs");
  const auto config = dir / "logs" / "config.yaml";
  std::ofstream(config) << comap::to_yaml(c);
  const std::string bin = COMAP_BIN_DIR;
  const std::vector<std::string> dds = {"--domain", std::to_string(domain), "--profile", profile};
  std::vector<cli::ChildProcess> workers;
  for (const char* id : {"w1", "w2"}) {
    auto args = dds;
    args.insert(args.end(), {"--id", id, "--threads", "1"});
    workers.emplace_back(id, bin + "/comap-rollout", args, (dir / "logs" / (std::string(id) + ".log")).string());
  }
  auto args = dds;
  args.insert(args.end(), {"--out", (dir / "run").string(), "--config", config.string(), "--min-workers", "2"});
  cli::ChildProcess learner("trainer", bin + "/comap-trainer", args, (dir / "logs" / "trainer.log").string());
  while (learner.running()) std::this_thread::sleep_for(50ms);
  for (auto& w : workers) w.stop();
  Run r = from_log(dir / "run" / "log.csv");
  const std::regex sent("sent in ([0-9]+) bytes"), policy(R"(policy version [0-9]+ \(([0-9]+) bytes\))");
  for (const char* id : {"w1", "w2"}) r.experience_bytes += sum_of(read_text(dir / "logs" / (std::string(id) + ".log")), sent);
  r.policy_bytes = 2 * sum_of(read_text(dir / "logs" / "trainer.log"), policy);  // each worker gets each version
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int updates = argc > 1 ? std::atoi(argv[1]) : 3;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 2;
  const int max_steps = argc > 3 ? std::atoi(argv[3]) : 300;
  const std::string profile = argc > 4 ? argv[4] : COMAP_LOOPBACK_PROFILE;
  auto lease = comap::dds::DomainLease::acquire(150, 199);
  if (!lease) {
    std::fprintf(stderr, "bench_training: no free DDS domain in [150, 199]\n");
    return 1;
  }
  const fs::path root = fs::temp_directory_path() / ("comap-bench-training-" + std::to_string(getpid()));
  const comap::Config c = config_of(updates, max_steps);
  std::printf("bench_training: %d updates of %d episodes (training.max_steps %d, default scenes), %d repeats, %u cores, "
              "profile %s\n",
              updates, c.training.environments, max_steps, repeats, std::thread::hardware_concurrency(), profile.c_str());
  std::printf("%-8s %-28s %10s %10s %12s %12s\n", "repeat", "run", "decisions", "env steps", "decisions/s", "steps/s");
  std::vector<double> ratios;
  long long rounds = 0, experience = 0, policy = 0;
  for (int k = 0; k < repeats; ++k) {
    fs::remove_all(root);
    // Alternating which goes first, so that neither always runs on a cold machine.
    Run a, b;
    if (k % 2 == 0) a = in_process(root / "inproc", c), b = over_dds(root / "dds", c, lease->domain(), profile);
    else b = over_dds(root / "dds", c, lease->domain(), profile), a = in_process(root / "inproc", c);
    std::printf("%-8d %-28s %10lld %10lld %12.2f %12.1f\n", k + 1, "in process (4 episodes)", a.decisions, a.env_steps,
                a.decisions / a.wall_s, a.env_steps / a.wall_s);
    std::printf("%-8d %-28s %10lld %10lld %12.2f %12.1f\n", k + 1, "DDS: learner + 2 workers", b.decisions, b.env_steps,
                b.decisions / b.wall_s, b.env_steps / b.wall_s);
    if (a.decisions != b.decisions) std::printf("  (the runs differ: %lld against %lld decisions)\n", a.decisions, b.decisions);
    ratios.push_back((b.decisions / b.wall_s) / (a.decisions / a.wall_s));
    rounds += updates;
    experience += b.experience_bytes;
    policy += b.policy_bytes;
  }
  fs::remove_all(root);
  std::sort(ratios.begin(), ratios.end());
  std::printf("\nsamples per second, DDS / in process: median %.2f (of %d)\n", ratios[ratios.size() / 2], repeats);
  std::printf("per round: %.0f bytes of experience (deflated episodes), %.0f bytes of policy (1 version x 2 workers)\n",
              static_cast<double>(experience) / rounds, static_cast<double>(policy) / rounds);
  return 0;
}
