#pragma once
// Evaluation the way the paper compares coordinators (Table 1, Figure 3):
// every planner on every scene for a number of seeded episodes, then the
// results as JSON, CSV, a paper-style table and figures.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"
#include "comap/episode/episode.hpp"
#include "comap/sim/scene_source.hpp"

namespace comap::episode {

using sim::resolve_scene;
using sim::SceneSource;

/// The scenes of a suite: "gibson-like" and "mp3d-like" (each size bin's
/// preset with scene seeds 1..per_bin), or "real" (the floor plans under
/// shared_dir/scenes/real). Throws for an unknown suite or a missing folder.
std::vector<SceneSource> suite_scenes(const std::string& suite, int per_bin, const std::string& shared_dir,
                                      const Config& config);

/// Size bins for the table: the paper's Gibson bins, its Matterport bins, or
/// one column per scene.
enum class Binning { kGibson, kMatterport, kPerScene };

/// A size bin: scenes of lo <= area < hi square metres.
struct SizeBin {
  std::string label;
  double lo{0};
  double hi{0};
};

/// The bins of a binning, smallest first; none for kPerScene.
std::vector<SizeBin> size_bins(Binning binning);

/// The binning a suite's table uses: gibson-like and mp3d-like take the
/// paper's bins, anything else (real, a list of scenes) one column per scene.
Binning binning_of_suite(const std::string& suite);

struct EvalSpec {
  Config config;
  std::vector<SceneSource> scenes;
  std::vector<std::string> planners;
  std::string local_planner{"fmm"};
  int episodes{1};
  int max_steps{0};  ///< 0: the paper's horizon
  int jobs{1};
  Binning binning{Binning::kPerScene};
  std::string suite;        ///< for the record only
  /// Where the first episode of each (scene, planner) draws its map and
  /// write_coverage_figures the evaluation's figures; empty: none.
  std::string figures_dir;
};

struct EpisodeRow {
  EpisodeResult result;
  int scene_index{0};
  int episode{0};
};

struct EvalResult {
  std::vector<EpisodeRow> rows;  ///< in (scene, planner, episode) order whatever the jobs did
};

/// Runs every (scene, planner, episode); `on_done(done, total, row)` after each.
/// Episode e on a scene uses the same seed for every planner, so they start alike.
EvalResult run_eval(const EvalSpec& spec,
                    const std::function<void(int, int, const EpisodeRow&)>& on_done = nullptr);

/// The seed of episode `e` on scene `scene` for a run seeded `seed`.
std::uint64_t episode_seed(std::uint64_t seed, int scene, int e);

/// Writes results.json, results.csv and table.md into `dir` (created), and
/// behaviour.md when the episodes counted their Behaviour, and returns the
/// table's text. Throws comap::Exception if a file cannot be written.
std::string write_results(const EvalSpec& spec, const EvalResult& result, const std::string& dir);

/// The paper's Table 1 layout in Markdown.
std::string results_table(const EvalSpec& spec, const EvalResult& result);
/// How the fleets moved, per planner and column (Behaviour, pooled over the
/// episodes): written as behaviour.md beside table.md by write_results.
std::string behaviour_table(const EvalSpec& spec, const EvalResult& result);

/// The final map with every robot's trajectory and goals in its own colour (Figure 3).
void write_trajectory_figure(const OccupancyMap& map, const EpisodeResult& result, const std::string& path);

/// The evaluation's figures in spec.figures_dir (figures.hpp): coverage per
/// scene comparing the planners, and steps per size bin and planner.
void write_coverage_figures(const EvalSpec& spec, const EvalResult& result);

/// Coverage over steps, one curve per planner (the mean over its episodes with
/// their spread), drawn by comap::plot to `path` (.png) and beside it as .svg.
void write_coverage_figure(const std::string& title, const std::vector<std::string>& planners,
                           const std::vector<std::vector<std::vector<double>>>& curves, const std::string& path);

}  // namespace comap::episode
