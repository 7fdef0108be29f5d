#include "comap/episode/figures.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "comap/plot/figures.hpp"

namespace comap::episode {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::size_t index_of(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) - names.begin();
}

/// One typed field of a JSON object, with an error that says where.
template <class T>
T get(const json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  const bool ok = it != object.end() && (std::is_same_v<T, std::string> ? it->is_string() : it->is_number());
  if (!ok)
    throw Exception(ErrorCode::kParseError, where + ": '" + key + "' missing or not a " +
                                                (std::is_same_v<T, std::string> ? "string" : "number"));
  return it->get<T>();
}

std::vector<std::string> string_list(const json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) return {};
  if (!it->is_array() || !std::all_of(it->begin(), it->end(), [](const json& v) { return v.is_string(); }))
    throw Exception(ErrorCode::kParseError, where + ": '" + key + "' is not a list of names");
  return it->get<std::vector<std::string>>();
}

/// Adds the names that only the episodes mention, in the order they appear.
void add_missing(std::vector<std::string>& names, const std::string& name) {
  if (index_of(names, name) == names.size()) names.push_back(name);
}

/// One bar chart of how the fleets moved: a per-episode value.
struct BehaviourMetric {
  const char* stem;
  const char* title;
  const char* y_label;
  double (*value)(const Behaviour&);
};

const std::vector<BehaviourMetric>& behaviour_metrics() {
  static const std::vector<BehaviourMetric> metrics = {
      {"idle", "robots idle: no goal, or standing at it", "% of robot-steps", [](const Behaviour& b) { return b.idle_pct(); }},
      {"overlap", "robots entering cells another robot had entered", "% of 0.5 m cells entered",
       [](const Behaviour& b) { return b.overlap_pct(); }},
      {"backtracking", "robots entering cells they had entered before", "% of 0.5 m cells entered",
       [](const Behaviour& b) { return b.backtrack_pct(); }},
      {"goal-switches", "goals replaced or dropped before they were reached", "per robot per 100 steps",
       [](const Behaviour& b) { return b.switches_per_100_steps(); }},
  };
  return metrics;
}

bool has_behaviour(const EvalFigures& f) {
  return !f.episodes.empty() &&
         std::all_of(f.episodes.begin(), f.episodes.end(), [](const FigureEpisode& e) { return e.behaviour.has_value(); });
}

}  // namespace

std::string file_stem(std::string name) {
  std::replace(name.begin(), name.end(), ':', '-');
  std::replace(name.begin(), name.end(), '/', '-');
  return name;
}

EvalFigures eval_figures(const EvalSpec& spec, const EvalResult& result) {
  EvalFigures f;
  f.source = "comap eval";
  f.suite = spec.suite;
  f.robots = spec.config.episode.robots;
  f.binning = spec.binning;
  for (const auto& s : spec.scenes) f.scenes.push_back(s.name);
  f.planners = spec.planners;
  for (const auto& row : result.rows)
    f.episodes.push_back({f.scenes.at(row.scene_index), row.result.scene_area_m2, row.result.planner, row.result.steps,
                          row.result.coverage_curve, row.result.behaviour});
  return f;
}

EvalFigures read_eval_figures(const std::string& path) {
  const std::string where = "results file '" + path + "'";
  std::ifstream in(path);
  if (!in) throw Exception(ErrorCode::kNotFound, where + ": cannot open (" + std::strerror(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().find_first_not_of(" \t\r\n") == std::string::npos)
    throw Exception(ErrorCode::kParseError, where + ": empty file");
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw Exception(ErrorCode::kParseError, where + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw Exception(ErrorCode::kParseError, where + ": not a JSON object");
  const json config = j.value("config", json::object());
  const json eval = config.is_object() ? config.value("eval", json::object()) : json::object();
  if (!eval.is_object()) throw Exception(ErrorCode::kParseError, where + ": 'config.eval' is not an object");
  EvalFigures f;
  f.source = where;
  f.suite = eval.contains("suite") ? get<std::string>(eval, "suite", where + " config.eval") : "";
  f.binning = binning_of_suite(f.suite);
  f.scenes = string_list(eval, "scenes", where + " config.eval");
  f.planners = string_list(eval, "planners", where + " config.eval");
  if (config.contains("episode") && config["episode"].is_object() && config["episode"].contains("robots"))
    f.robots = get<int>(config["episode"], "robots", where + " config.episode");
  const auto episodes = j.find("episodes");
  if (episodes == j.end() || !episodes->is_array())
    throw Exception(ErrorCode::kParseError, where + ": no 'episodes' list");
  if (episodes->empty()) throw Exception(ErrorCode::kInvalidArgument, where + ": no episodes");
  for (std::size_t i = 0; i < episodes->size(); ++i) {
    const json& e = (*episodes)[i];
    const std::string at = where + " episode " + std::to_string(i);
    if (!e.is_object()) throw Exception(ErrorCode::kParseError, at + ": not an object");
    FigureEpisode ep{get<std::string>(e, "scene", at),
                     get<double>(e, "scene_area_m2", at),
                     get<std::string>(e, "planner", at),
                     get<int>(e, "steps", at),
                     {},
                     std::nullopt};
    const auto curve = e.find("coverage_curve");
    if (curve == e.end())
      throw Exception(ErrorCode::kParseError, at + ": no 'coverage_curve' (results.json has carried the curves since "
                                                   "comap draws its figures from it: run that evaluation again)");
    if (!curve->is_array() || curve->empty() ||
        !std::all_of(curve->begin(), curve->end(), [](const json& v) { return v.is_number(); }))
      throw Exception(ErrorCode::kParseError, at + ": 'coverage_curve' is not a non-empty list of numbers");
    ep.coverage_curve = curve->get<std::vector<double>>();
    if (const auto b = e.find("behaviour"); b != e.end()) {
      const std::string bat = at + " behaviour";
      if (!b->is_object()) throw Exception(ErrorCode::kParseError, bat + ": not an object");
      ep.behaviour = Behaviour{get<long>(*b, "robot_steps", bat),     get<long>(*b, "idle_robot_steps", bat),
                               get<long>(*b, "cell_entries", bat),    get<long>(*b, "overlap_entries", bat),
                               get<long>(*b, "backtrack_entries", bat), get<long>(*b, "goal_switches", bat),
                               get<double>(*b, "path_m", bat)};
    }
    add_missing(f.scenes, ep.scene);
    add_missing(f.planners, ep.planner);
    f.episodes.push_back(std::move(ep));
  }
  return f;
}

std::vector<std::string> eval_figure_names(const EvalFigures& f) {
  std::vector<std::string> names;
  for (const auto& scene : f.scenes) names.push_back(file_stem(scene) + "__coverage");
  const std::string suite = f.suite.empty() ? "scenes" : file_stem(f.suite);
  names.push_back(suite + "__steps");
  if (has_behaviour(f))
    for (const auto& m : behaviour_metrics()) names.push_back(suite + "__" + m.stem);
  return names;
}

std::vector<std::string> write_eval_figures(const EvalFigures& f, const std::string& dir) {
  for (const auto& p : f.planners)
    if (std::none_of(f.episodes.begin(), f.episodes.end(), [&](const FigureEpisode& e) { return e.planner == p; }))
      throw Exception(ErrorCode::kInvalidArgument, f.source + ": planner '" + p + "' has no episodes");
  for (const auto& s : f.scenes)
    if (std::none_of(f.episodes.begin(), f.episodes.end(), [&](const FigureEpisode& e) { return e.scene == s; }))
      throw Exception(ErrorCode::kInvalidArgument, f.source + ": scene '" + s + "' has no episodes");
  fs::create_directories(dir);
  std::vector<std::string> written;
  const std::string robots = f.robots > 0 ? ", " + std::to_string(f.robots) + " robots" : "";
  const std::vector<std::string> names = eval_figure_names(f);
  auto stem = [&](std::size_t figure) { return (fs::path(dir) / names.at(figure)).string(); };

  for (std::size_t i = 0; i < f.scenes.size(); ++i) {
    const std::string& scene = f.scenes[i];
    std::vector<plot::CoverageSeries> series;
    std::size_t runs = 0;
    for (const auto& p : f.planners) {
      plot::CoverageSeries s{p, {}};
      for (const auto& e : f.episodes)
        if (e.scene == scene && e.planner == p) s.episodes.push_back(e.coverage_curve);
      runs = std::max(runs, s.episodes.size());
      // A planner may have run on other scenes only; it is left out here.
      if (!s.episodes.empty()) series.push_back(std::move(s));
    }
    const std::string spread = runs > 1 ? " (mean ± s.d. over " + std::to_string(runs) + " episodes)" : "";
    written.push_back(plot::write_coverage_figure("coverage on " + scene + robots + spread, series, stem(i)).png);
  }

  // Per size bin (the table's columns) and planner: the steps, then how the fleets moved.
  auto bar_chart = [&](const std::string& title, const std::string& y_label, auto value, std::size_t figure) {
    plot::BarChart chart;
    std::vector<SizeBin> bins = size_bins(f.binning);
    if (bins.empty())
      for (const auto& s : f.scenes) bins.push_back({s, 0, 0});
    for (const auto& b : bins) chart.groups.push_back(b.label);
    chart.series = f.planners;
    std::vector<std::vector<std::vector<double>>> samples(f.planners.size(), std::vector<std::vector<double>>(bins.size()));
    for (const auto& e : f.episodes) {
      std::size_t b = 0;
      if (f.binning == Binning::kPerScene)
        b = index_of(f.scenes, e.scene);
      else
        while (b + 1 < bins.size() && !(e.scene_area_m2 >= bins[b].lo && e.scene_area_m2 < bins[b].hi)) ++b;
      samples[index_of(f.planners, e.planner)][b].push_back(value(e));
    }
    for (const auto& per_planner : samples) {
      chart.values.emplace_back();
      for (const auto& s : per_planner) chart.values.back().push_back(plot::summarize(s));
    }
    chart.title = title + robots + " (mean ± s.d. over episodes)";
    chart.y_label = y_label;
    plot::FigureSize size;
    size.width_px = std::max(size.width_px, 300 * static_cast<int>(bins.size()) + 160);
    written.push_back(plot::write_bar_chart(chart, stem(figure), size).png);
  };
  std::size_t figure = f.scenes.size();
  bar_chart("time to explore", "steps", [](const FigureEpisode& e) { return static_cast<double>(e.steps); }, figure++);
  if (has_behaviour(f))
    for (const auto& m : behaviour_metrics())
      bar_chart(m.title, m.y_label, [&](const FigureEpisode& e) { return m.value(*e.behaviour); }, figure++);
  return written;
}

void write_coverage_figures(const EvalSpec& spec, const EvalResult& result) {
  if (spec.figures_dir.empty()) return;
  write_eval_figures(eval_figures(spec, result), spec.figures_dir);
}

void write_coverage_figure(const std::string& title, const std::vector<std::string>& planners,
                           const std::vector<std::vector<std::vector<double>>>& curves, const std::string& path) {
  std::vector<plot::CoverageSeries> series;
  for (std::size_t p = 0; p < planners.size() && p < curves.size(); ++p) series.push_back({planners[p], curves[p]});
  plot::write_coverage_figure(title, series, (fs::path(path).parent_path() / fs::path(path).stem()).string());
}

}  // namespace comap::episode
