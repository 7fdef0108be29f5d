// The episode as a training environment, timed the way a trainer uses it:
//   1. reset(seed) against a fresh Episode for each seed (the anchor: what
//      every episode cost before reset existed), the same episodes either way;
//   2. K = 1, 2, 4 episodes stepped side by side (Environments) with one
//      batched plan per round: decisions and steps per second, wall and CPU.
//   bench_environments [--scene S ...] [--episodes N] [--steps N] [--planner P]
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "comap/core/memory.hpp"
#include "comap/episode/environments.hpp"
#include "comap/episode/episode.hpp"
#include "comap/episode/eval.hpp"

using namespace comap;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  comap::keep_freed_memory();  // as the services and comap eval do
  std::vector<std::string> scenes{"gibson-middle:1", "mp3d-large:1"};
  int episodes = 4;
  int steps = 250;
  std::string planner = "coscan";
  CLI::App app{"bench_environments: reset against a fresh episode, and K episodes side by side"};
  app.add_option("--scene", scenes, "scene specs")->capture_default_str();
  app.add_option("--episodes", episodes, "episodes (seeds) per measurement")->capture_default_str()->check(CLI::Range(1, 64));
  app.add_option("--steps", steps, "horizon of each episode")->capture_default_str()->check(CLI::Range(1, 100000));
  app.add_option("--planner", planner, "global planner")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  episode::EpisodeOptions o;
  o.global_planner = planner;
  o.config.sim.threads = 1;
  o.max_steps = steps;
  std::printf("planner %s, 3 robots, %d episodes of at most %d steps per row, rendering on one thread\n\n",
              planner.c_str(), episodes, steps);

  std::printf("## reset(seed) against a fresh Episode per seed (the anchor), the same episodes\n\n");
  std::printf("| scene | fresh: setup ms/episode | reset: setup ms/episode | setup ratio | fresh: steps/s | reset: steps/s | same episodes |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& spec : scenes) {
    const Scene scene = episode::resolve_scene(spec, o.config).build();
    double fresh_setup = 0, fresh_wall = 0, reset_setup = 0, reset_wall = 0;
    int fresh_steps = 0, reset_steps = 0;
    std::vector<std::vector<double>> fresh_curves, reset_curves;
    for (int e = 0; e < episodes; ++e) {
      o.config.seed = episode::episode_seed(1, 0, e);
      const auto t0 = Clock::now();
      episode::Episode ep(scene, o);  // a copy of the scene, as eval hands each episode
      fresh_setup += since(t0);
      const auto r = ep.run();
      fresh_wall += since(t0);
      fresh_steps += r.steps;
      fresh_curves.push_back(r.coverage_curve);
    }
    o.config.seed = episode::episode_seed(1, 0, 0);
    auto t0 = Clock::now();
    episode::Episode ep(scene, o);
    reset_setup += since(t0);
    for (int e = 0; e < episodes; ++e) {
      if (e > 0) {
        t0 = Clock::now();
        ep.reset(episode::episode_seed(1, 0, e));
        reset_setup += since(t0);
      }
      const auto t1 = Clock::now();
      const auto r = ep.run();
      reset_wall += since(t1);
      reset_steps += r.steps;
      reset_curves.push_back(r.coverage_curve);
    }
    reset_wall += reset_setup;
    // The first reset row pays one construction: the anchor's cost once, then resets.
    std::printf("| %s | %.1f | %.1f | %.2fx | %.0f | %.0f | %s |\n", spec.c_str(), 1e3 * fresh_setup / episodes,
                1e3 * reset_setup / episodes, fresh_setup / reset_setup, fresh_steps / fresh_wall, reset_steps / reset_wall,
                fresh_curves == reset_curves ? "yes" : "NO");
  }

  std::printf("\n## K episodes side by side (Environments), one batched plan per round, on %s\n\n", scenes.front().c_str());
  std::printf("| K | threads | decisions | steps | wall s | CPU s | decisions/s | steps/s | steps/s per CPU-second | wall speedup vs K=1 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  const Scene scene = episode::resolve_scene(scenes.front(), o.config).build();
  double base_rate = 0;
  for (int k : {1, 2, 4}) {
    std::vector<std::uint64_t> seeds;
    for (int e = 0; e < k; ++e) seeds.push_back(episode::episode_seed(1, 0, e));
    episode::Environments envs(scene, o, seeds);
    const auto policy = planning::make_global_planner(planner, o.config);
    const double c0 = cpu_seconds();
    const auto t0 = Clock::now();
    const auto results = envs.run(*policy);
    const double wall = since(t0), cpu = cpu_seconds() - c0;
    int decisions = 0, total_steps = 0;
    for (const auto& r : results) decisions += r.global_plans, total_steps += r.steps;
    const double rate = total_steps / wall;
    if (k == 1) base_rate = rate;
    std::printf("| %d | %d | %d | %d | %.2f | %.2f | %.1f | %.0f | %.0f | %.2fx |\n", k, envs.threads(), decisions,
                total_steps, wall, cpu, decisions / wall, rate, total_steps / cpu, rate / base_rate);
  }
}
