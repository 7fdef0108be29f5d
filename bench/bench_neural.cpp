// The NeuralCoMapping actor's and critics' forward on one thread (issue 14's
// target: the whole neural plan <= 10 ms on one core; this is the network
// alone, from a ready graph). Every row is the median of its repeats in CPU
// time of the process (so a BLAS thread would count) beside wall time, and
// as a ratio to an anchor measured in the same run: one 256 x 256 x 256
// float matrix product through the same libtorch, which tracks how fast this
// shared machine's core and BLAS are at the moment.
//   bench_neural [repeats]
#include <torch/utils.h>

#include <ATen/core/grad_mode.h>
#include <c10/core/InferenceMode.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "bench_util.hpp"
#include "comap/neural/network.hpp"
#include "comap/neural/policy.hpp"
#include "comap/neural/threads.hpp"

using namespace comap;
using namespace comap::neural;

namespace {

struct Timing {
  double cpu_ms{0}, wall_ms{0};
};

Timing time_it(int repeats, const std::function<void()>& f) {
  f();  // warm up: first-call allocations
  std::vector<double> cpu, wall;
  for (int i = 0; i < repeats; ++i) {
    const double c0 = bench::cpu_seconds();
    const auto w0 = std::chrono::steady_clock::now();
    f();
    wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    cpu.push_back(bench::cpu_seconds() - c0);
  }
  return {bench::median(cpu) * 1e3, bench::median(wall) * 1e3};
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::stoi(argv[1]) : 51;
  const bool openblas = use_threads(1);
  torch::set_num_interop_threads(1);
  torch::manual_seed(0);
  Actor actor;
  actor->eval();
  torch::manual_seed(0);
  Actor no_history(ActorConfig{.use_history = false});  // the ablation, to show what the history sets cost
  no_history->eval();
  Critic authors_critic(CriticKind::kAuthors), light_critic(CriticKind::kLight);
  std::printf("actor parameters %lld (%s); critic parameters: authors %lld, light %lld; threads 1 (OpenBLAS pinned: %s)\n\n",
              static_cast<long long>(parameter_count(*actor)), actor->config().architecture().c_str(),
              static_cast<long long>(parameter_count(*authors_critic)),
              static_cast<long long>(parameter_count(*light_critic)), openblas ? "yes" : "not OpenBLAS");

  const auto a = torch::randn({256, 256}), b = torch::randn({256, 256});
  const Timing anchor = time_it(repeats, [&] { (void)torch::mm(a, b); });
  std::printf("| what | CPU ms | wall ms | x anchor (256^3 matmul %.3f ms CPU) |\n|---|---|---|---|\n", anchor.cpu_ms);
  auto row = [&](const std::string& what, const Timing& t) {
    std::printf("| %s | %.3f | %.3f | %.1f |\n", what.c_str(), t.cpu_ms, t.wall_ms, t.cpu_ms / anchor.cpu_ms);
    std::fflush(stdout);
  };

  struct Case {
    int robots, frontiers, history;
  };
  for (const Case c : {Case{3, 100, 12}, Case{8, 300, 32}}) {
    const Graph g = random_graph({.robots = c.robots, .frontiers = c.frontiers, .history_robots = c.history,
                                  .history_goals = c.history},
                                 1);
    const std::string name = std::to_string(c.robots) + " robots, " + std::to_string(g.frontier_count()) +
                             " frontier nodes, " + std::to_string(c.history) + " + " + std::to_string(c.history) +
                             " history";
    const GraphBatch batch = make_batch({g});
    row("make_batch, " + name, time_it(repeats, [&] { (void)make_batch({g}); }));
    {
      c10::InferenceMode inference;
      row("actor forward (inference mode), " + name, time_it(repeats, [&] { (void)actor->forward(batch); }));
      row("actor forward + deterministic choice (LEMON), " + name, time_it(repeats, [&] {
            (void)choose_deterministic(actor->forward(batch).logits, batch);
          }));
      row("actor without the history sets (ablation), " + name, time_it(repeats, [&] { (void)no_history->forward(batch); }));
    }
    row("actor forward with autograd + backward, " + name, time_it(repeats / 5 + 1, [&] {
          actor->zero_grad();
          actor->forward(batch).logits.masked_select(batch.pair_mask()).sum().backward();
        }));
    const GraphBatch twelve = make_batch(std::vector<Graph>(12, g));
    c10::InferenceMode inference;
    const Timing t12 = time_it(repeats / 5 + 1, [&] { (void)actor->forward(twelve); });
    row("actor forward, 12 such graphs in one batch, per graph", {t12.cpu_ms / 12, t12.wall_ms / 12});
  }
  c10::InferenceMode inference;
  const auto channels = torch::rand({1, kCriticChannels, kPooledSize, kPooledSize});
  row("critic forward, authors' (6 x 120 x 120)", time_it(repeats / 5 + 1, [&] { (void)authors_critic->forward(channels); }));
  row("critic forward, light (6 x 120 x 120)", time_it(repeats, [&] { (void)light_critic->forward(channels); }));
  return 0;
}
