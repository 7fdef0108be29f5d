// The comap command.
//   comap demo [--seed S] [--out DIR]
//   comap eval (--scene NAME|PATH.yaml ... | --suite gibson-like|mp3d-like|real) --planner p1,p2,...
//              --robots N --episodes E --seed S [--max-steps M] [--jobs J] [--out DIR]
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "comap/core/config.hpp"
#include "comap/core/log.hpp"
#include "comap/episode/eval.hpp"
#include "comap/planning/global_planner.hpp"

namespace fs = std::filesystem;
using namespace comap;

namespace {

/// Options every subcommand shares: a config file and key=value overrides.
struct Common {
  std::string config_file;
  std::vector<std::string> overrides;
  std::string log_level = "info";

  void add(CLI::App* app) {
    app->add_option("--config", config_file, "YAML config (config/default.yaml lists every key)");
    app->add_option("--set", overrides, "override one config key, e.g. --set planning.global_period_steps=20");
    app->add_option("--log-level", log_level, "trace, debug, info, warn, error or off");
  }
  Config load() const {
    Config c = config_file.empty() ? Config{} : load_config(config_file);
    for (const auto& o : overrides) apply_override(c, o);
    return c;
  }
};

void check_planners(const std::vector<std::string>& planners) {
  const auto valid = planning::global_planner_names();
  for (const auto& p : planners)
    if (std::find(valid.begin(), valid.end(), p) == valid.end()) planning::make_global_planner(p);  // throws with the list
}

std::string shared_dir() {
  if (const char* env = std::getenv("COMAP_SHARED_DIR"); env && *env) return env;
  if (fs::is_directory("../shared")) return "../shared";
  return COMAP_SHARED_DIR;
}

/// A one-line progress bar on stderr (a line per update when stderr is not a terminal).
void progress_bar(int done, int total, const std::string& what) {
  const int width = 30, filled = total ? width * done / total : width;
  const bool tty = isatty(fileno(stderr));
  std::fprintf(stderr, "%s[%s%s] %d/%d %s%s", tty ? "\r\033[K" : "", std::string(filled, '#').c_str(),
               std::string(width - filled, '.').c_str(), done, total, what.c_str(), tty && done < total ? "" : "\n");
  std::fflush(stderr);
}

std::string describe(const episode::EpisodeRow& row) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s %s #%d: %.1f %% in %d steps (%s)", row.result.scene.c_str(),
                row.result.planner.c_str(), row.episode, row.result.coverage_pct, row.result.steps,
                row.result.terminated_by.c_str());
  return buf;
}

int run_eval(const Common& common, const std::vector<std::string>& scenes, const std::string& suite,
             const std::vector<std::string>& planners, int robots, int episodes, std::uint64_t seed, int max_steps,
             int jobs, int per_bin, const std::string& local_planner, const std::string& out) {
  episode::EvalSpec spec;
  spec.config = common.load();
  spec.config.seed = seed;
  spec.config.episode.robots = robots;
  init_logging("comap", common.log_level);
  check_planners(planners);
  spec.planners = planners;
  spec.local_planner = local_planner;
  spec.episodes = episodes;
  spec.max_steps = max_steps;
  spec.jobs = jobs;
  spec.suite = suite;
  if (!suite.empty()) {
    spec.scenes = episode::suite_scenes(suite, per_bin, shared_dir(), spec.config);
    spec.binning = suite == "gibson-like" ? episode::Binning::kGibson
                   : suite == "mp3d-like" ? episode::Binning::kMatterport
                                          : episode::Binning::kPerScene;
  } else {
    for (const auto& s : scenes) spec.scenes.push_back(episode::resolve_scene(s, spec.config));
  }
  spec.figures_dir = (fs::path(out) / "figures").string();
  spdlog::info("effective config:\n{}", to_yaml(spec.config));
  const int total = static_cast<int>(spec.scenes.size() * spec.planners.size()) * episodes;
  std::fprintf(stderr, "comap eval: %zu scene(s) x %zu planner(s) x %d episode(s) = %d episodes, %d robots, %d job(s)\n",
               spec.scenes.size(), spec.planners.size(), episodes, total, robots, jobs);
  const auto t0 = std::chrono::steady_clock::now();
  const auto result = episode::run_eval(spec, [&](int done, int n, const episode::EpisodeRow& row) {
    progress_bar(done, n, describe(row));
  });
  episode::write_coverage_figures(spec, result);
  const std::string table = episode::write_results(spec, result, out);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "\n" << table << "\nwrote " << out << "/results.json, results.csv, table.md and figures/ in "
            << static_cast<int>(s) << " s\n";
  return 0;
}

int run_demo(const Common& common, std::uint64_t seed, const std::string& scene_spec, const std::string& planner,
             const std::string& out) {
  episode::EvalSpec spec;
  spec.config = common.load();
  spec.config.seed = seed;
  init_logging("comap", common.log_level);
  check_planners({planner});
  spec.planners = {planner};
  spec.scenes = {episode::resolve_scene(scene_spec, spec.config)};
  fs::create_directories(out);
  spdlog::info("effective config:\n{}", to_yaml(spec.config));

  episode::EpisodeOptions o;
  o.config = spec.config;
  o.config.seed = episode::episode_seed(seed, 0, 0);
  o.global_planner = planner;
  std::printf("comap demo: %d robots explore %s with the %s planner (seed %llu)\n", o.config.episode.robots,
              spec.scenes[0].name.c_str(), planner.c_str(), static_cast<unsigned long long>(seed));
  episode::Episode ep(spec.scenes[0].build(), o);
  std::printf("scene: %.1f m² of explorable floor; horizon %d steps\n", ep.scene().explorable_area_m2, ep.max_steps());
  const auto t0 = std::chrono::steady_clock::now();
  episode::EpisodeRow row{ep.run([](int step, double cov) {
                            if (step % 100 == 0) std::printf("  step %5d  coverage %5.1f %%\n", step, cov);
                          }),
                          0, 0};
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("done: %.1f %% coverage in %d steps (%s), %d global plans of %.1f ms on average, %d bumps; %.0f steps/s\n",
              row.result.coverage_pct, row.result.steps, row.result.terminated_by.c_str(), row.result.global_plans,
              row.result.global_plan_ms_mean, row.result.bumps, row.result.steps / s);
  episode::EvalResult result{{row}};
  episode::write_results(spec, result, out);
  episode::write_trajectory_figure(ep.map(), row.result, (fs::path(out) / "map.png").string());
  episode::write_coverage_figure("coverage on " + row.result.scene, {planner}, {{row.result.coverage_curve}},
                                 (fs::path(out) / "coverage.png").string());
  std::printf("wrote %s/map.png, coverage.png, results.json, results.csv, table.md\n", out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"comap: multi-robot active mapping (NeuralCoMapping, CVPR 2022) on DDS"};
  app.require_subcommand(1);

  Common demo_common, eval_common;
  std::uint64_t demo_seed = 1;
  std::string demo_out = "out/demo", demo_scene = "gibson-large:1", demo_planner = "coscan";
  auto* demo = app.add_subcommand("demo", "one episode, 3 robots, a procedural scene; writes maps and results.json");
  demo->add_option("--seed", demo_seed, "seed for spawns and noise");
  demo->add_option("--out", demo_out, "output folder");
  demo->add_option("--scene", demo_scene, "NAME[:SEED] preset or PATH.yaml");
  demo->add_option("--planner", demo_planner, "global planner");
  demo_common.add(demo);

  std::vector<std::string> scenes, planners;
  std::string suite, out = "out/eval", local_planner = "fmm";
  int robots = 3, episodes = 1, max_steps = 0, jobs = 1, per_bin = 3;
  std::uint64_t seed = 1;
  auto* eval = app.add_subcommand("eval", "every planner on every scene, the paper's way; writes results and figures");
  auto* scene_opt = eval->add_option("--scene", scenes, "NAME[:SEED] preset (gibson-small ... mp3d-large) or PATH.yaml");
  auto* suite_opt = eval->add_option("--suite", suite, "gibson-like, mp3d-like or real");
  scene_opt->excludes(suite_opt);
  eval->add_option("--planner", planners, "comma-separated global planners")->delimiter(',')->required();
  eval->add_option("--robots", robots, "robots per episode")->check(CLI::Range(1, 256));
  eval->add_option("--episodes", episodes, "episodes per scene and planner")->check(CLI::Range(1, 100000));
  eval->add_option("--seed", seed, "seed of the run");
  eval->add_option("--max-steps", max_steps, "horizon (0: the paper's, 5000 or 10000 steps)")->check(CLI::NonNegativeNumber);
  eval->add_option("--jobs", jobs, "episodes run in parallel")->check(CLI::Range(1, 256));
  eval->add_option("--scenes-per-bin", per_bin, "scenes per size bin in a procedural suite")->check(CLI::Range(1, 1000));
  eval->add_option("--local-planner", local_planner, "fmm or ompl");
  eval->add_option("--out", out, "output folder");
  eval_common.add(eval);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*demo) return run_demo(demo_common, demo_seed, demo_scene, demo_planner, demo_out);
    if (scenes.empty() && suite.empty()) throw Exception(ErrorCode::kInvalidArgument, "comap eval: give --scene or --suite");
    return run_eval(eval_common, scenes, suite, planners, robots, episodes, seed, max_steps, jobs, per_bin, local_planner,
                    out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "comap: %s\n", e.what());
    return 1;
  }
}
