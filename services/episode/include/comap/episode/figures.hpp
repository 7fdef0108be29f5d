#pragma once
// The figures of an evaluation, drawn by comap::plot: coverage over steps per
// scene (one curve per planner, mean and spread over episodes) and the steps
// per size bin and planner with error bars (the paper's tables at a glance).
// `comap eval` draws them from its run; `comap plot` draws the same from the
// results.json files it wrote.

#include <optional>
#include <string>
#include <vector>

#include "comap/episode/behaviour.hpp"
#include "comap/episode/eval.hpp"

namespace comap::episode {

/// What the figures need of one episode.
struct FigureEpisode {
  std::string scene;
  double scene_area_m2{0};
  std::string planner;
  int steps{0};
  std::vector<double> coverage_curve;  ///< percent after each step, index 0 before the first
  std::optional<Behaviour> behaviour;  ///< when the episode counted it
};

/// What the figures need of one evaluation.
struct EvalFigures {
  std::string source;  ///< "results file 'PATH'" or "comap eval": names it in errors
  std::string suite;   ///< names the bar chart; empty: "scenes"
  int robots{0};
  Binning binning{Binning::kPerScene};
  std::vector<std::string> scenes;    ///< in the evaluation's order
  std::vector<std::string> planners;  ///< in the evaluation's order
  std::vector<FigureEpisode> episodes;
};

/// From a finished run.
EvalFigures eval_figures(const EvalSpec& spec, const EvalResult& result);

/// From a results.json that `comap eval` wrote. Throws comap::Exception
/// naming the file and what is wrong: missing, empty, not JSON, no episodes,
/// an episode without a field the figures need (the coverage curve came into
/// results.json with the figures: run older evaluations again), a planner or
/// scene listed in the config that has no episodes.
EvalFigures read_eval_figures(const std::string& results_json);

/// Writes SCENE__coverage.{png,svg} per scene and SUITE__steps.{png,svg} into
/// `dir` (created), and when every episode counted its Behaviour
/// SUITE__idle, __overlap, __backtracking and __goal-switches (per episode,
/// mean and spread per bin and planner), and returns the PNGs' paths. Throws for a planner without
/// episodes or a scene without episodes, naming the source.
std::vector<std::string> write_eval_figures(const EvalFigures& figures, const std::string& dir);

/// The figures write_eval_figures draws, as file names without folder or
/// extension, in the order it draws them.
std::vector<std::string> eval_figure_names(const EvalFigures& figures);

/// A name as a file name: ':' and '/' become '-' (gibson-large:1 -> gibson-large-1).
std::string file_stem(std::string name);

}  // namespace comap::episode
