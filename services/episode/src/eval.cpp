#include "comap/episode/eval.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "comap/core/rng.hpp"
#include "comap/mapping/map_image.hpp"
#include "comap/planning/global_planner.hpp"
#include "comap/sim/map_loader.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::episode {
namespace {

namespace fs = std::filesystem;

/// The config as JSON, through the same field list as the YAML reader and writer.
struct JsonWriter {
  nlohmann::json* out;
  template <class T>
  void field(const char* key, const T& value, const Check<T>& = any_value<T>()) {
    (*out)[key] = value;
  }
  template <class S>
  void section(const char* key, S& s) {
    JsonWriter w{&(*out)[key]};
    s.visit(w);
  }
};

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw Exception(ErrorCode::kIoError, "cannot write '" + path.string() + "'");
}

/// Coverage to 0.01 %: the figures need no more, and 17 digits a step would swell results.json.
std::vector<double> rounded_curve(const std::vector<double>& curve) {
  std::vector<double> out;
  out.reserve(curve.size());
  for (double c : curve) out.push_back(std::round(c * 100.0) / 100.0);
  return out;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace

std::vector<SizeBin> size_bins(Binning binning) {
  switch (binning) {
    case Binning::kGibson: return {{"Small (< 35 m²)", 0, 35}, {"Middle (35-70 m²)", 35, 70}, {"Large (> 70 m²)", 70, 1e9}};
    case Binning::kMatterport:
      return {{"Small (< 100 m²)", 0, 100}, {"Middle (100-300 m²)", 100, 300}, {"Large (> 300 m²)", 300, 1e9}};
    case Binning::kPerScene: break;
  }
  return {};
}

Binning binning_of_suite(const std::string& suite) {
  return suite == "gibson-like" ? Binning::kGibson : suite == "mp3d-like" ? Binning::kMatterport : Binning::kPerScene;
}

std::vector<SceneSource> suite_scenes(const std::string& suite, int per_bin, const std::string& shared_dir,
                                      const Config& config) {
  std::vector<SceneSource> out;
  if (suite == "gibson-like" || suite == "mp3d-like") {
    const std::string prefix = suite == "gibson-like" ? "gibson-" : "mp3d-";
    for (const char* size : {"small", "middle", "large"})
      for (int s = 1; s <= per_bin; ++s) out.push_back(resolve_scene(prefix + size + ":" + std::to_string(s), config));
    return out;
  }
  if (suite == "real") {
    const fs::path dir = fs::path(shared_dir) / "scenes" / "real";
    if (!fs::is_directory(dir))
      throw Exception(ErrorCode::kNotFound, "suite real: no folder '" + dir.string() + "' (the shared floor plans)");
    std::vector<fs::path> maps;
    for (const auto& e : fs::directory_iterator(dir))
      if (fs::is_regular_file(e.path() / "map.yaml")) maps.push_back(e.path() / "map.yaml");
    std::sort(maps.begin(), maps.end());
    for (const auto& m : maps) out.push_back(resolve_scene(m.string(), config));
    if (out.empty()) throw Exception(ErrorCode::kNotFound, "suite real: no */map.yaml under '" + dir.string() + "'");
    return out;
  }
  throw Exception(ErrorCode::kNotFound, "unknown suite '" + suite + "' (valid: gibson-like, mp3d-like, real)");
}

std::uint64_t episode_seed(std::uint64_t seed, int scene, int e) {
  return Rng(seed).fork(static_cast<std::uint64_t>(scene) * 100003ULL + static_cast<std::uint64_t>(e)).next_u64() >> 16;
}

EvalResult run_eval(const EvalSpec& spec, const std::function<void(int, int, const EpisodeRow&)>& on_done) {
  struct Item {
    int scene, planner, episode;
  };
  std::vector<Item> items;
  for (int s = 0; s < static_cast<int>(spec.scenes.size()); ++s)
    for (int p = 0; p < static_cast<int>(spec.planners.size()); ++p)
      for (int e = 0; e < spec.episodes; ++e) items.push_back({s, p, e});
  // Scenes are built once each, up front: every planner runs on the same one.
  std::vector<Scene> scenes;
  for (const auto& src : spec.scenes) scenes.push_back(src.build());
  if (!spec.figures_dir.empty()) fs::create_directories(spec.figures_dir);
  // Planners too, up front, one instance each shared by every episode
  // (planners are const and thread-safe, their randomness the episode's): a
  // learned one loads its model once, and a model it cannot use fails the
  // run before any episode, not after the other planners' episodes.
  std::vector<std::shared_ptr<const planning::GlobalPlanner>> planners;
  for (const auto& name : spec.planners) planners.push_back(planning::make_global_planner(name, spec.config));

  EvalResult result;
  result.rows.resize(items.size());
  std::atomic<std::size_t> next{0};
  std::mutex report;
  int done = 0;
  std::exception_ptr failure;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < items.size();) {
      try {
        const Item it = items[i];
        EpisodeOptions o;
        o.config = spec.config;
        o.config.seed = episode_seed(spec.config.seed, it.scene, it.episode);
        o.config.sim.threads = 1;  // parallelism comes from --jobs
        o.global_planner = spec.planners[it.planner];
        o.planner = planners[it.planner];
        o.local_planner = spec.local_planner;
        o.max_steps = spec.max_steps;
        Episode episode(scenes[it.scene], o);
        EpisodeRow row{episode.run(), it.scene, it.episode};
        if (!spec.figures_dir.empty() && it.episode == 0) {
          std::string file = row.result.scene + "__" + row.result.planner + ".png";
          std::replace(file.begin(), file.end(), ':', '-');
          write_trajectory_figure(episode.map(), row.result, (fs::path(spec.figures_dir) / file).string());
        }
        std::lock_guard lock(report);
        result.rows[i] = std::move(row);
        ++done;
        if (on_done) on_done(done, static_cast<int>(items.size()), result.rows[i]);
      } catch (...) {
        std::lock_guard lock(report);
        if (!failure) failure = std::current_exception();
        next = items.size();
      }
    }
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < std::max(1, spec.jobs); ++j) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  return result;
}

namespace {

/// A table's columns: the size bins, or one per scene.
std::vector<SizeBin> table_columns(const EvalSpec& spec) {
  std::vector<SizeBin> bins = size_bins(spec.binning);
  if (bins.empty())
    for (std::size_t s = 0; s < spec.scenes.size(); ++s) bins.push_back({spec.scenes[s].name, 0, 0});
  return bins;
}

int column_of(const EvalSpec& spec, const std::vector<SizeBin>& bins, const EpisodeRow& row) {
  if (spec.binning == Binning::kPerScene) return row.scene_index;
  for (std::size_t b = 0; b < bins.size(); ++b)
    if (row.result.scene_area_m2 >= bins[b].lo && row.result.scene_area_m2 < bins[b].hi) return static_cast<int>(b);
  return static_cast<int>(bins.size()) - 1;
}

}  // namespace

std::string behaviour_table(const EvalSpec& spec, const EvalResult& result) {
  const std::vector<SizeBin> bins = table_columns(spec);
  const std::size_t P = spec.planners.size(), B = bins.size();
  std::vector<std::vector<Behaviour>> sum(P, std::vector<Behaviour>(B));
  std::vector<std::vector<int>> n(P, std::vector<int>(B, 0));
  for (const auto& row : result.rows) {
    if (!row.result.behaviour) continue;
    const auto p = std::find(spec.planners.begin(), spec.planners.end(), row.result.planner) - spec.planners.begin();
    const int b = column_of(spec, bins, row);
    sum[p][b] += *row.result.behaviour;
    ++n[p][b];
  }
  std::ostringstream t;
  t << "| Method |";
  for (const auto& b : bins) t << " " << b.label << " idle (%) | overlap (%) | backtracking (%) | goal switches / 100 steps |";
  t << "\n|---|";
  for (std::size_t b = 0; b < B; ++b) t << "---|---|---|---|";
  t << "\n";
  for (std::size_t p = 0; p < P; ++p) {
    t << "| " << spec.planners[p] << " |";
    for (std::size_t b = 0; b < B; ++b) {
      const Behaviour& s = sum[p][b];
      if (!n[p][b]) t << " - | - | - | - |";
      else
        t << " " << fixed(s.idle_pct(), 1) << " | " << fixed(s.overlap_pct(), 1) << " | " << fixed(s.backtrack_pct(), 1)
          << " | " << fixed(s.switches_per_100_steps(), 2) << " |";
    }
    t << "\n";
  }
  t << "\nPooled over the episodes of each column. Idle: robot-steps without a goal or at the goal. Overlap and "
       "backtracking: of the 0.5 m cells the robots entered, those another robot, or the same one, had entered "
       "before. Goal switches: goals replaced or dropped before the robot reached them.\n";
  return t.str();
}

std::string results_table(const EvalSpec& spec, const EvalResult& result) {
  const std::vector<SizeBin> bins = table_columns(spec);
  auto column = [&](const EpisodeRow& row) { return column_of(spec, bins, row); };
  // Means per (planner, column).
  const std::size_t P = spec.planners.size(), B = bins.size();
  std::vector<std::vector<double>> cov(P, std::vector<double>(B, 0)), steps(P, std::vector<double>(B, 0));
  std::vector<std::vector<int>> n(P, std::vector<int>(B, 0));
  for (const auto& row : result.rows) {
    const auto p = std::find(spec.planners.begin(), spec.planners.end(), row.result.planner) - spec.planners.begin();
    const int b = column(row);
    cov[p][b] += row.result.coverage_pct, steps[p][b] += row.result.steps, ++n[p][b];
  }
  std::ostringstream t;
  t << "| Method |";
  for (const auto& b : bins) t << " " << b.label << " Cov. (%) | Time (#steps) | vs best other |";
  t << "\n|---|";
  for (std::size_t b = 0; b < B; ++b) t << "---|---|---|";
  t << "\n";
  for (std::size_t p = 0; p < P; ++p) {
    t << "| " << spec.planners[p] << " |";
    for (std::size_t b = 0; b < B; ++b) {
      if (!n[p][b]) {
        t << " - | - | - |";
        continue;
      }
      const double c = cov[p][b] / n[p][b], s = steps[p][b] / n[p][b];
      double best_other = 0;
      for (std::size_t q = 0; q < P; ++q)
        if (q != p && n[q][b] && (best_other == 0 || steps[q][b] / n[q][b] < best_other)) best_other = steps[q][b] / n[q][b];
      t << " " << fixed(c, 1) << " | " << fixed(s, 1) << " | ";
      if (best_other > 0) {
        const double delta = 100.0 * (s - best_other) / best_other;
        t << (delta >= 0.05 ? "+" : "") << fixed(std::abs(delta) < 0.05 ? 0.0 : delta, 1) << " %";
      }
      else {
        t << "-";
      }
      t << " |";
    }
    t << "\n";
  }
  int episodes_per_cell = spec.episodes;
  t << "\n" << spec.config.episode.robots << " robots; means over " << episodes_per_cell
    << " episode(s) per scene; \"vs best other\" compares the mean steps with the best other planner's.\n";
  return t.str();
}

std::string write_results(const EvalSpec& spec, const EvalResult& result, const std::string& dir) {
  fs::create_directories(dir);
  nlohmann::json j;
  Config copy = spec.config;
  JsonWriter w{&j["config"]};
  copy.visit(w);
  j["config"]["eval"] = {{"planners", spec.planners},
                         {"local_planner", spec.local_planner},
                         {"episodes", spec.episodes},
                         {"max_steps", spec.max_steps},
                         {"jobs", spec.jobs},
                         {"suite", spec.suite}};
  for (const auto& s : spec.scenes) j["config"]["eval"]["scenes"].push_back(s.name);
  j["episodes"] = nlohmann::json::array();
  std::ostringstream csv;
  csv << "scene,scene_area_m2,planner,robots,seed,episode,coverage_pct,steps,terminated_by,global_plan_ms_mean,bumps\n";
  for (const auto& row : result.rows) {
    const auto& r = row.result;
    j["episodes"].push_back({{"scene", r.scene},
                             {"scene_area_m2", r.scene_area_m2},
                             {"planner", r.planner},
                             {"robots", r.robots},
                             {"seed", r.seed},
                             {"episode", row.episode},
                             {"coverage_pct", r.coverage_pct},
                             {"steps", r.steps},
                             {"terminated_by", r.terminated_by},
                             {"reward", r.reward},  // under the config's episode.*_reward, written beside
                             {"global_plan_ms_mean", r.global_plan_ms_mean},
                             {"bumps", r.bumps},
                             {"coverage_curve", rounded_curve(r.coverage_curve)}});
    if (const auto& b = r.behaviour)
      j["episodes"].back()["behaviour"] = {{"robot_steps", b->robot_steps},
                                           {"idle_robot_steps", b->idle_robot_steps},
                                           {"cell_entries", b->cell_entries},
                                           {"overlap_entries", b->overlap_entries},
                                           {"backtrack_entries", b->backtrack_entries},
                                           {"goal_switches", b->goal_switches},
                                           {"path_m", b->path_m}};
    csv << r.scene << "," << fixed(r.scene_area_m2, 2) << "," << r.planner << "," << r.robots << "," << r.seed << ","
        << row.episode << "," << fixed(r.coverage_pct, 3) << "," << r.steps << "," << r.terminated_by << ","
        << fixed(r.global_plan_ms_mean, 3) << "," << r.bumps << "\n";
  }
  write_file(fs::path(dir) / "results.json", j.dump(2) + "\n");
  write_file(fs::path(dir) / "results.csv", csv.str());
  const std::string table = results_table(spec, result);
  write_file(fs::path(dir) / "table.md", table);
  if (std::any_of(result.rows.begin(), result.rows.end(), [](const EpisodeRow& r) { return r.result.behaviour; }))
    write_file(fs::path(dir) / "behaviour.md", behaviour_table(spec, result));
  return table;
}

void write_trajectory_figure(const OccupancyMap& map, const EpisodeResult& result, const std::string& path) {
  mapping::MapDrawing d;
  d.crop_to_explored = true;
  d.pixels_per_cell = 3;
  for (const auto& rec : result.robot_records) {
    std::vector<Point2> trajectory;
    for (const Pose2& p : rec.trajectory) trajectory.push_back(p.translation());
    d.robots.push_back({rec.trajectory.back(), trajectory, rec.goals, rec.id.str()});
  }
  mapping::write_map_png(map, path, d);
}

}  // namespace comap::episode
