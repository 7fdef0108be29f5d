// Episode throughput: environment steps per second for 3 robots on one core,
// the full pipeline (simulation and depth, mapping, local planning, global
// planning), and where the time goes.
//   bench_episode [planner] [scene-preset:seed ...]
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "comap/core/memory.hpp"
#include "comap/episode/episode.hpp"
#include "comap/episode/eval.hpp"

using namespace comap;

int main(int argc, char** argv) try {
  comap::keep_freed_memory();  // as the services do: the in-process episode plans as fast as theirs
  const std::string planner = argc > 1 ? argv[1] : "coscan";
  if (planner == "-h" || planner == "--help") {
    std::printf("usage: bench_episode [planner] [scene-preset:seed ...]\n");
    return 0;
  }
  std::vector<std::string> scenes;
  for (int i = 2; i < argc; ++i) scenes.push_back(argv[i]);
  if (scenes.empty()) scenes = {"gibson-small:1", "gibson-middle:1", "gibson-large:1", "mp3d-middle:1"};
  std::printf("planner %s, 3 robots, one core (rendering on one thread)\n\n", planner.c_str());
  std::printf("| scene | steps | coverage | steps/s | sim + depth | mapping | local planning | global planning | other |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  episode::TimeSplit total;
  double wall_total = 0;
  int steps_total = 0;
  for (const auto& spec : scenes) {
    episode::EpisodeOptions o;
    o.global_planner = planner;
    o.config.sim.threads = 1;
    o.config.seed = episode::episode_seed(1, 0, 0);
    const Config c;
    episode::Episode ep(episode::resolve_scene(spec, c).build(), o);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = ep.run();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& t = ep.time_split();
    const double other = wall - t.sim - t.mapping - t.local_planning - t.global_planning;
    auto pct = [&](double v) { return 100.0 * v / wall; };
    std::printf("| %s | %d | %.1f %% | %.0f | %.0f %% | %.0f %% | %.0f %% | %.0f %% | %.0f %% |\n", spec.c_str(), r.steps,
                r.coverage_pct, r.steps / wall, pct(t.sim), pct(t.mapping), pct(t.local_planning), pct(t.global_planning),
                pct(other));
    total.sim += t.sim, total.mapping += t.mapping, total.local_planning += t.local_planning;
    total.global_planning += t.global_planning;
    wall_total += wall;
    steps_total += r.steps;
  }
  const double other = wall_total - total.sim - total.mapping - total.local_planning - total.global_planning;
  std::printf("| all | %d | | %.0f | %.0f %% | %.0f %% | %.0f %% | %.0f %% | %.0f %% |\n", steps_total,
              steps_total / wall_total, 100 * total.sim / wall_total, 100 * total.mapping / wall_total,
              100 * total.local_planning / wall_total, 100 * total.global_planning / wall_total, 100 * other / wall_total);
  std::printf("\nper step (all scenes): sim + depth %.3f ms, mapping %.3f ms, local planning %.3f ms, global planning %.3f ms\n",
              1e3 * total.sim / steps_total, 1e3 * total.mapping / steps_total, 1e3 * total.local_planning / steps_total,
              1e3 * total.global_planning / steps_total);
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_episode: %s\n", e.what());
  return 2;
}
