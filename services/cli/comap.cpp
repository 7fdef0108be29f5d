// The comap command.
//   comap demo [--seed S] [--out DIR] [--inproc]     one episode (over DDS, or in this process)
//   comap eval (--scene NAME|PATH.yaml ... | --suite gibson-like|mp3d-like|real) --planner p1,p2,...
//              --robots N --episodes E --seed S [--max-steps M] [--jobs J] [--out DIR]
//   comap up [--scene S] [--planner P] ...           every service as its own process, restarted when it
//                                                    exits, until Ctrl-C
//   comap robot add [--id ID] [--near ID | --pose x,y,theta]
//   comap robot remove ID
//   comap status                                     services, episode, robots on the domain
//   comap plot RESULTS.json... [--out DIR]           the figures of evaluations, drawn again
//   comap train [--out DIR | --resume DIR] [--init MODEL.pt] [--workers N]  PPO for the neural planner
//   comap policy push MODEL.pt [--version N]          a policy to the learned planners of a running fleet
// Every subcommand that talks DDS takes --domain and --profile (default: the
// loopback profile, which keeps all traffic on 127.0.0.1). demo, eval and up
// take --config, --set and --crop (a floor plan larger than 48 m keeps its centre).
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "comap/core/config.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/log.hpp"
#include "comap/core/memory.hpp"
#include "comap/core/version.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/domain_lease.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/roster.hpp"
#include "comap/dds/topics.hpp"
#include "comap/episode/eval.hpp"
#include "comap/episode/figures.hpp"
#include "comap/neural/register.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/healthPubSubTypes.h"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/planning/global_planner.hpp"
#include "comap/planning/local_planner.hpp"
#include "comap/sim/scene_generator.hpp"
#include "comap/plot/learning.hpp"
#include "recorder.hpp"
#include "services.hpp"
#include "sim_restarts.hpp"
#include "policy.hpp"
#include "view.hpp"
#include "train.hpp"

namespace fs = std::filesystem;
using namespace comap;

namespace {

/// Options every subcommand shares: a config file and key=value overrides.
struct Common {
  std::string config_file;
  std::vector<std::string> overrides;
  std::string log_level = "info";
  bool crop = false;

  void add(CLI::App* app) {
    app->add_option("--config", config_file, "YAML config (config/default.yaml lists every key)");
    app->add_option("--set", overrides, "override one config key, e.g. --set planning.global_period_steps=20");
    app->add_option("--log-level", log_level, "trace, debug, info, warn, error or off");
    app->add_flag("--crop", crop,
                  "a floor plan larger than 48 x 48 m (or map.size_cells) keeps its centre, instead of the map "
                  "growing to hold it (map.crop)");
  }
  Config load() const {
    Config c = config_file.empty() ? Config{} : load_config(config_file);
    for (const auto& o : overrides) apply_override(c, o);
    if (crop) c.map.crop = true;
    return c;
  }
};

void check_planners(const std::vector<std::string>& planners) {
  const auto valid = planning::global_planner_names();
  std::string list;
  for (const auto& p : planners) list += (list.empty() ? "" : ",") + p;
  std::set<std::string> seen;
  for (const auto& p : planners) {
    if (p.empty())
      throw Exception(ErrorCode::kInvalidArgument,
                      "--planner '" + list + "': an empty planner name; separate names by single commas");
    // A second run of one planner would be a second table row of the same name.
    if (!seen.insert(p).second)
      throw Exception(ErrorCode::kInvalidArgument, "--planner '" + list + "': '" + p + "' is given twice");
    if (std::find(valid.begin(), valid.end(), p) == valid.end()) planning::make_global_planner(p);  // throws with the list
  }
}

/// "a,b" -> {a, b}. Empty names stay ("a,,b", "a,") so that check_planners
/// refuses them; CLI11's delimiter would drop them without a word.
std::vector<std::string> split_commas(const std::vector<std::string>& words) {
  std::vector<std::string> out;
  for (const auto& w : words) {
    std::size_t begin = 0;
    for (std::size_t comma; (comma = w.find(',', begin)) != std::string::npos; begin = comma + 1)
      out.push_back(w.substr(begin, comma - begin));
    out.push_back(w.substr(begin));
  }
  return out;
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
    spec.binning = episode::binning_of_suite(suite);
  } else {
    for (const auto& s : scenes) spec.scenes.push_back(episode::resolve_scene(s, spec.config));
  }
  sim::check_unique_scene_names(spec.scenes);
  spec.figures_dir = (fs::path(out) / "figures").string();
  // At debug: the terminal leads with what matters; results.json keeps the config.
  spdlog::debug("effective config:\n{}", to_yaml(spec.config));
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

/// The figures of results.json files (and of learning logs, *.csv), as eval draws them.
int run_plot(const std::vector<std::string>& files, const std::string& out) {
  // Every input is read and checked before anything is drawn, so one bad
  // file, or two that would draw the same figure, leaves no figure changed.
  std::vector<episode::EvalFigures> evals;
  std::vector<std::pair<std::string, plot::LearningLog>> logs;
  std::map<std::string, std::string> drawn_by;
  auto claim = [&](const std::string& name, const std::string& file) {
    const auto [it, fresh] = drawn_by.emplace(name, file);
    if (!fresh)
      throw Exception(ErrorCode::kAlreadyExists, "comap plot: '" + file + "' and '" + it->second + "' both draw '" +
                                                     name + "': plot them into separate --out folders");
  };
  for (const auto& file : files) {
    if (fs::path(file).extension() == ".csv") {
      logs.emplace_back(file, plot::read_learning_log(file));
      claim(fs::path(file).stem().string() + "__learning", file);
    } else {
      evals.push_back(episode::read_eval_figures(file));
      for (const auto& name : episode::eval_figure_names(evals.back())) claim(name, file);
    }
  }
  for (const auto& [file, log] : logs) {
    const std::string title = "learning curves: " + fs::path(file).filename().string();
    const std::string stem = (fs::path(out) / (fs::path(file).stem().string() + "__learning")).string();
    std::printf("wrote %s and .svg\n", plot::write_learning_curves(log, title, stem).png.c_str());
  }
  for (const auto& f : evals)
    for (const auto& png : episode::write_eval_figures(f, out)) std::printf("wrote %s and .svg\n", png.c_str());
  return 0;
}

/// The DDS side of a subcommand: which domain, which profile.
struct DdsOptions {
  std::uint32_t domain = 0;
  std::string profile;

  void add(CLI::App* app, const char* domain_help = "DDS domain id") {
    app->add_option("--domain", domain, domain_help)->check(CLI::Range(0, 232))->envname("COMAP_DOMAIN");
    app->add_option("--profile", profile, "Fast DDS XML profile (default: " + comap::dds::default_profile_path() + ")");
  }
};

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  if (!(f << text)) throw Exception(ErrorCode::kIoError, "cannot write '" + path + "'");
}

/// A domain of its own for a demo over DDS, so that it meets no other run,
/// another demo included (tests draw 1..200 and keep 220..232).
comap::dds::DomainLease private_domain() {
  auto lease = comap::dds::DomainLease::acquire(201, 219);
  if (!lease) throw Exception(ErrorCode::kFailedPrecondition, "all 19 demo domains (201..219) are in use by other demos; "
                                                         "pass --domain");
  return std::move(*lease);
}

/// The services plan on the one map the mapping service fuses from every
/// robot's frames: a decentralised planner (each robot on the map it builds
/// alone) runs in process only. Builds the planner, so a missing model fails here too.
void check_service_planner(const std::string& planner, const Config& config) {
  if (planning::make_global_planner(planner, config)->decentralised())
    throw Exception(ErrorCode::kInvalidArgument,
                    "--planner " + planner + ": it plans each robot alone on the map it builds itself, and the " +
                        "services fuse every robot's frames into one map: run it in process (comap eval, comap demo --inproc)");
}

int run_demo(const Common& common, std::uint64_t seed, const std::string& scene_spec, const std::string& planner,
             const std::string& out, int max_steps, bool inproc, DdsOptions dds_options, bool domain_given) {
  episode::EvalSpec spec;
  spec.config = common.load();
  spec.config.seed = seed;
  init_logging("comap", common.log_level);
  check_planners({planner});
  if (!inproc) check_service_planner(planner, spec.config);
  spec.planners = {planner};
  spec.max_steps = max_steps;
  spec.scenes = {episode::resolve_scene(scene_spec, spec.config)};
  fs::create_directories(out);
  // At debug: the terminal leads with what matters; results.json keeps the config.
  spdlog::debug("effective config:\n{}", to_yaml(spec.config));

  episode::EpisodeOptions o;
  o.config = spec.config;
  // The seed as given, as comap up and comap-sim take it (their episode k has
  // seed + k, referee::EpisodeSeries): `comap demo --seed S` is the episode
  // `comap up --seed S --mode lockstep` starts with. comap eval draws its
  // episodes' seeds from its run's seed instead (episode::episode_seed).
  o.config.seed = seed;
  o.global_planner = planner;
  o.max_steps = max_steps;
  std::printf("comap demo: %d robots explore %s with the %s planner (seed %llu)%s\n", o.config.episode.robots,
              spec.scenes[0].name.c_str(), planner.c_str(), static_cast<unsigned long long>(seed),
              inproc ? ", in process" : "");
  const auto t0 = std::chrono::steady_clock::now();
  episode::EpisodeRow row{{}, 0, 0};
  std::optional<OccupancyMap> final_map;
  if (inproc) {
    episode::Episode ep(spec.scenes[0].build(), o);
    std::printf("scene: %.1f m² of explorable floor; horizon %d steps\n", ep.scene().explorable_area_m2, ep.max_steps());
    row.result = ep.run([](int step, double cov) {
      if (step % 100 == 0) std::printf("  step %5d  coverage %5.1f %%\n", step, cov);
    });
    final_map = ep.map();
  } else {
    // The three services as processes on a domain of their own; the result
    // is what they publish, recorded here.
    std::optional<comap::dds::DomainLease> lease;
    if (!domain_given) dds_options.domain = lease.emplace(private_domain()).domain();
    cli::ServiceSpec r;
    r.domain = dds_options.domain;
    r.profile = dds_options.profile;
    r.config_file = (fs::path(out) / "config.yaml").string();
    write_text(r.config_file, to_yaml(o.config));
    r.scene = scene_spec, r.planner = planner, r.seed = o.config.seed, r.robots = o.config.episode.robots;
    r.max_steps = max_steps;
    r.log_dir = (fs::path(out) / "logs").string();
    r.log_level = common.log_level;
    comap::dds::Participant participant(dds_options.domain, "comap-demo", dds_options.profile);
    cli::Recorder recorder(participant, false);
    std::printf("services: comap-mapping, comap-planner, comap-sim on DDS domain %u (logs in %s)\n", r.domain,
                r.log_dir.c_str());
    auto services = cli::start_services(r);
    comap::dds::install_stop_handlers();
    int printed = -1;
    bool header = false;
    while (!recorder.done()) {
      recorder.poll();
      const auto& st = recorder.status();
      if (st && !header) {
        std::printf("scene: %.1f m² of explorable floor; horizon %u steps\n", st->scene_area_m2(), st->max_steps());
        header = true;
      }
      // On crossing each hundred, not at it: the recorder keeps the latest
      // status only, so the sample of step 100 itself may never be seen.
      if (st && static_cast<int>(st->step()) / 100 > printed / 100) {
        printed = static_cast<int>(st->step());
        std::printf("  step %5u  coverage %5.1f %%\n", st->step(), st->coverage_pct());
        std::fflush(stdout);
      }
      for (auto& s : services)
        if (!s.running())
          throw Exception(ErrorCode::kInternal, "service " + s.name() + " exited with code " +
                                                    std::to_string(s.exit_code()) + " (see " + s.log_path() + ")");
      if (comap::dds::stop_requested()) throw Exception(ErrorCode::kInternal, "interrupted");
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    // Let the last patches and poses in, then stop the services.
    for (int i = 0; i < 50; ++i) recorder.poll(), std::this_thread::sleep_for(std::chrono::milliseconds(2));
    for (auto& s : services) s.stop();
    row.result = recorder.result(planner, o.config.seed);
    if (recorder.map()) final_map = *recorder.map();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  episode::EvalResult result{{row}};
  episode::write_results(spec, result, out);
  if (final_map) episode::write_trajectory_figure(*final_map, row.result, (fs::path(out) / "map.png").string());
  episode::write_coverage_figure("coverage on " + row.result.scene, {planner}, {{row.result.coverage_curve}},
                                 (fs::path(out) / "coverage.png").string());
  std::printf("wrote %s/map.png, coverage.png, results.json, results.csv, table.md\n", out.c_str());
  // The result last, where the eye lands when the run ends.
  std::printf("done: %.1f %% coverage in %d steps (%s), %d global plans of %.1f ms on average, %d bumps; %.0f steps/s\n",
              row.result.coverage_pct, row.result.steps, row.result.terminated_by.c_str(), row.result.global_plans,
              row.result.global_plan_ms_mean, row.result.bumps, row.result.steps / s);
  return 0;
}

/// The extra arguments $COMAP_UP_EXTRA_ARGS_<NAME> gives service `name`
/// (split at spaces): a way to pass a service an option of its own, and for
/// tests, a bad one that makes it exit at every start.
std::vector<std::string> extra_args(const std::string& name) {
  std::string var = "COMAP_UP_EXTRA_ARGS_" + name;
  std::transform(var.begin(), var.end(), var.begin(), [](unsigned char c) { return std::toupper(c); });
  std::vector<std::string> out;
  if (const char* v = std::getenv(var.c_str())) {
    std::istringstream words(v);
    for (std::string w; words >> w;) out.push_back(w);
  }
  return out;
}

int run_up(const Common& common, cli::ServiceSpec r, const cli::RestartPolicy& policy, const std::string& out) {
  init_logging("comap", common.log_level);
  Config config = common.load();
  config.seed = r.seed;
  config.episode.robots = r.robots;
  check_planners({r.planner});
  check_service_planner(r.planner, config);
  (void)episode::resolve_scene(r.scene, config);  // a bad scene fails here, not in a child
  fs::create_directories(out);
  r.config_file = (fs::path(out) / "config.yaml").string();
  write_text(r.config_file, to_yaml(config));
  r.log_dir = (fs::path(out) / "logs").string();
  r.log_level = common.log_level;
  // A state file of an earlier run is not this run's map, even for an
  // episode of the same number.
  r.mapping_state = (fs::path(out) / "mapping.state").string();
  fs::remove(r.mapping_state);
  comap::dds::install_stop_handlers();

  auto say = [](const std::string& line) {
    std::fprintf(stderr, "comap up: %s\n", line.c_str());
    std::fflush(stderr);
  };
  comap::dds::Participant participant(r.domain, "comap-up", r.profile);
  cli::SimulatorRestarts sim_restarts(participant, r, say);
  auto launches = cli::service_launches(r);
  for (auto& l : launches) {
    auto args = l.name == "sim" ? [&sim_restarts] { return sim_restarts.args(); } : l.args;
    l.args = [args, extra = extra_args(l.name)] {
      auto a = args();
      a.insert(a.end(), extra.begin(), extra.end());
      return a;
    };
  }
  cli::Supervisor supervisor(std::move(launches), policy, say);
  supervisor.start();
  const bool realtime = r.mode == "realtime";
  char how[160];
  std::snprintf(how, sizeof how, "%s, %s", realtime ? ("real time at " + CLI::detail::to_string(r.rate_hz) + " Hz").c_str()
                                                    : "lockstep",
                r.episodes == 0 ? "episode after episode until stopped"
                                : (std::to_string(r.episodes) + (r.episodes == 1 ? " episode" : " episodes")).c_str());
  std::printf("comap up: %s with %d robots, the %s planner, %s, on DDS domain %u\n", r.scene.c_str(), r.robots,
              r.planner.c_str(), how, r.domain);
  for (const auto& s : supervisor.services())
    std::printf("  %-8s pid %d  log %s\n", s.launch.name.c_str(), s.process->pid(), s.launch.log_path.c_str());
  if (policy.enabled)
    std::printf("a service that exits is restarted (at most %d times in %.0f s; the map is kept in %s)\n",
                policy.max_restarts, std::chrono::duration<double>(policy.window).count(), r.mapping_state.c_str());
  std::printf("add a robot:  comap robot add --domain %u\n", r.domain);
  std::printf("see the fleet: comap status --domain %u\n", r.domain);
  std::printf("Ctrl-C stops them\n");
  std::fflush(stdout);
  int code = 0;
  while (!comap::dds::stop_requested()) {
    sim_restarts.poll();
    if (auto why = supervisor.poll()) {
      std::fprintf(stderr, "comap up: %s; stopping the others\n", why->c_str());
      code = 1;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  supervisor.stop();
  std::printf("comap up: stopped\n");
  return code;
}

std::string request_id() {
  return std::to_string(getpid()) + "-" +
         std::to_string(std::chrono::steady_clock::now().time_since_epoch().count() % 1000000007);
}

/// Sends one fleet request and waits for the simulator's reply.
template <class PubSub>
int fleet_request(const DdsOptions& o, const char* topic, typename PubSub::type request, const std::string& what,
                  double timeout_s) {
  namespace t = comap::dds::topics;
  comap::dds::Participant participant(o.domain, "comap-robot", o.profile);
  comap::dds::Writer<PubSub> writer(participant, topic, t::stream());
  comap::dds::Reader<msg::FleetReplyPubSubType> replies(participant, t::kFleetReply, t::stream());
  const auto timeout = std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  // Both directions must be matched: the request's reader and the reply's writer.
  const auto matched_by = std::chrono::steady_clock::now() + timeout;
  while ((writer.matched_readers() < 1 || replies.matched_writers() < 1) && std::chrono::steady_clock::now() < matched_by)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (writer.matched_readers() < 1 || replies.matched_writers() < 1)
    throw Exception(ErrorCode::kNotFound, "no simulator on DDS domain " + std::to_string(o.domain) + " (waited " +
                                              CLI::detail::to_string(timeout_s) + " s; is `comap up` running?)");
  request.request_id(request_id());
  writer.write(request);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto reply = replies.take(std::chrono::milliseconds(100));
    if (!reply || reply->request_id() != request.request_id()) continue;
    if (!reply->ok()) {
      std::fprintf(stderr, "comap robot %s: refused: %s\n", what.c_str(), reply->error().c_str());
      return 1;
    }
    std::printf("robot '%s' %s\n", reply->robot_id().c_str(), what == "add" ? "added" : "removed");
    return 0;
  }
  throw Exception(ErrorCode::kInternal, "the simulator did not answer within " + CLI::detail::to_string(timeout_s) + " s");
}

void check_robot_id(const std::string& id, const char* what) {
  if (auto ok = make_robot_id(id, what); !ok) throw Exception(ok.error());
}

int run_robot_add(const DdsOptions& o, const std::string& id, const std::string& near, const std::vector<double>& pose,
                  double timeout_s) {
  // The simulator checks these too: refused here, the user hears why at once.
  if (!id.empty()) check_robot_id(id, "--id");
  if (!near.empty()) check_robot_id(near, "--near");
  msg::SpawnRequest r;
  r.robot_id(id);
  r.near_robot_id(near);
  if (!pose.empty()) {
    if (pose.size() != 3 || !std::all_of(pose.begin(), pose.end(), [](double v) { return std::isfinite(v); }))
      throw Exception(ErrorCode::kInvalidArgument, "--pose takes x,y,theta: three finite numbers");
    r.has_pose(true);
    r.pose(comap::dds::to_msg(Pose2(pose[0], pose[1], pose[2])));
  }
  return fleet_request<msg::SpawnRequestPubSubType>(o, comap::dds::topics::kSpawn, r, "add", timeout_s);
}

int run_robot_remove(const DdsOptions& o, const std::string& id, double timeout_s) {
  check_robot_id(id, "robot remove");
  msg::RemoveRequest r;
  r.robot_id(id);
  return fleet_request<msg::RemoveRequestPubSubType>(o, comap::dds::topics::kRemove, r, "remove", timeout_s);
}

/// "42s", "3m05s", "2h07m": how long since `started_ms` (ms since the Unix
/// epoch); "?" from a service too old to say.
std::string uptime(std::uint64_t started_ms, std::int64_t now_ms) {
  if (started_ms == 0) return "?";
  const std::int64_t s = std::max<std::int64_t>(0, (now_ms - static_cast<std::int64_t>(started_ms)) / 1000);
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%llds", static_cast<long long>(s));
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%lldm%02llds", static_cast<long long>(s / 60), static_cast<long long>(s % 60));
  else std::snprintf(buf, sizeof buf, "%lldh%02lldm", static_cast<long long>(s / 3600), static_cast<long long>(s / 60 % 60));
  return buf;
}

/// ", 12 rejected (foreign_sender 10, not_finite 2)", or nothing.
std::string rejected_by_reason(const msg::ServiceHealth& h) {
  if (!h.rejected()) return "";
  std::string out = ", " + std::to_string(h.rejected()) + " rejected";
  std::string reasons;
  for (const auto& c : h.rejections()) reasons += (reasons.empty() ? "" : ", ") + c.reason() + " " + std::to_string(c.count());
  return reasons.empty() ? out : out + " (" + reasons + ")";
}

/// `expect`: services that must be live (a health probe): it stops listening
/// once all are seen, and exits 1 naming those that were not.
int run_status(const DdsOptions& o, double wait_s, const std::vector<std::string>& expect) {
  namespace t = comap::dds::topics;
  comap::dds::Participant participant(o.domain, "comap-status", o.profile);
  comap::dds::Reader<msg::ServiceHealthPubSubType> health(participant, t::kHealth, t::presence());
  comap::dds::Reader<msg::EpisodeStatusPubSubType> episodes(participant, t::kEpisode, t::state_stream());
  comap::dds::FleetRoster robots(participant);
  comap::dds::Reader<msg::TrainingStatusPubSubType> trainings(participant, t::kTrainingStatus, t::training_round());
  // Discovery and the transient-local state take a moment to arrive.
  std::map<std::string, msg::ServiceHealth> services;
  std::optional<msg::EpisodeStatus> episode;
  std::optional<msg::TrainingStatus> training;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(wait_s * 1000));
  while (std::chrono::steady_clock::now() < deadline) {
    while (auto s = health.take_sample()) {
      if (s->data) services[s->data->service()] = *s->data;
      else
        for (auto it = services.begin(); it != services.end();)
          it = it->second.state() == "stopped" ? services.erase(it) : std::next(it);
    }
    while (auto e = episodes.take()) episode = *e;
    while (auto tr = trainings.take()) training = *tr;
    robots.poll();
    if (!expect.empty() &&
        std::all_of(expect.begin(), expect.end(), [&](const std::string& name) { return services.count(name); }))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("DDS domain %u\n", o.domain);
  std::printf("services seen: %zu\n", services.size());
  const auto now_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  for (const auto& [name, h] : services)
    std::printf("  %-16s pid %-7d %-8s up %-8s restarts %-3u step %-6u %s%s\n", name.c_str(), h.pid(),
                h.state().c_str(), uptime(h.started_ms(), now_ms).c_str(), h.restarts(), h.step(), h.detail().c_str(),
                rejected_by_reason(h).c_str());
  if (episode)
    std::printf("episode %u on %s: step %u of %u, coverage %.1f %% (%.1f of %.1f m²)%s%s\n", episode->episode(),
                episode->scene().c_str(), episode->step(), episode->max_steps(), episode->coverage_pct(),
                episode->explored_m2(), episode->scene_area_m2(), episode->done() ? ", done: " : "",
                episode->reason().c_str());
  else
    std::printf("no episode\n");
  std::printf("robots alive: %zu", robots.alive().size());
  for (const auto& [id, info] : robots.alive())
    std::printf(" %s%s", id.str().c_str(), info.source() == "sim" ? "" : (" (" + info.source() + ")").c_str());
  std::printf("\n");
  if (training) {
    std::string workers;
    for (const auto& w : training->workers()) workers += " " + w;
    std::printf("training %s: %s, update %u of %u, round %u, %llu decisions learned from, return %+.3f, coverage "
                "%.1f %%; workers:%s; episodes lost %u, stale %u, refused %u\n",
                training->run().c_str(), training->state().c_str(), training->update(), training->updates(),
                training->round(), static_cast<unsigned long long>(training->decisions()), training->episode_return(),
                training->coverage_pct(), workers.empty() ? " none" : workers.c_str(), training->lost_episodes(),
                training->stale_batches(), training->refused_batches());
  }
  std::vector<std::string> missing;
  for (const auto& name : expect)
    if (!services.count(name)) missing.push_back("'" + name + "'");
  if (!missing.empty()) {
    std::fprintf(stderr, "comap status: no live service %s on DDS domain %u (listened %s s)\n",
                 CLI::detail::join(missing, ", ").c_str(), o.domain, CLI::detail::to_string(wait_s).c_str());
    return 1;
  }
  return services.empty() && !episode && !training ? 2 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  comap::keep_freed_memory();  // as the services do: the in-process episode plans as fast as theirs
  comap::neural::register_neural_planner();
  CLI::App app{"comap: multi-robot active mapping (NeuralCoMapping, CVPR 2022) on DDS"};
  app.require_subcommand(1);
  // Every option's default in --help (subcommands inherit it); set before the options are added.
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", version_line("comap"));
  const auto names = [](const std::vector<std::string>& v) { return CLI::detail::join(v, ", "); };
  const std::string scene_help = "NAME[:SEED] (NAME: " + names(sim::scene_preset_names()) + ") or PATH.yaml";
  const std::string planner_help = "global planner: " + names(planning::global_planner_names());
  const std::string local_planner_help = "local planner: " + names(planning::local_planner_names());

  Common demo_common, eval_common;
  std::uint64_t demo_seed = 1;
  std::string demo_out = "out/demo", demo_scene = "gibson-large:1", demo_planner = "coscan";
  auto* demo = app.add_subcommand("demo", "one episode, 3 robots, a procedural scene; writes maps and results.json");
  demo->add_option("--seed", demo_seed, "seed for spawns and noise")->check(comap::dds::seed_validator());
  demo->add_option("--out", demo_out, "output folder");
  demo->add_option("--scene", demo_scene, scene_help);
  demo->add_option("--planner", demo_planner, planner_help);
  int demo_max_steps = 0;
  bool demo_inproc = false;
  DdsOptions demo_dds;
  demo->add_option("--max-steps", demo_max_steps, "horizon (0: the paper's)")->check(comap::dds::integer_at_least(0));
  demo->add_flag("--inproc", demo_inproc, "run the episode in this process instead of as DDS services");
  demo_dds.add(demo, "DDS domain id (private to this demo unless given)");
  demo->get_option("--domain")->default_str("a free one in 201..219");
  demo_common.add(demo);

  Common up_common;
  cli::ServiceSpec up;
  up.scene = "gibson-large:1";
  up.planner = "coscan";
  // A fleet that stays up: real time, episode after episode. Lockstep is
  // for tests and benchmarks, and one lockstep episode is over in seconds.
  up.mode = "realtime";
  up.episodes = 0;
  std::string up_out = "out/up";
  cli::RestartPolicy up_restart;
  bool up_no_restart = false;
  double up_restart_window_s = 60;
  auto* up_cmd = app.add_subcommand("up", "start every service as its own process, restart one that exits; Ctrl-C "
                                          "stops them");
  DdsOptions up_dds;
  up_dds.add(up_cmd);
  up_cmd->add_option("--scene", up.scene, scene_help);
  up_cmd->add_option("--planner", up.planner, planner_help);
  up_cmd->add_option("--local-planner", up.local_planner, local_planner_help);
  up_cmd->add_option("--seed", up.seed, "seed for spawns, noise and planners")->check(comap::dds::seed_validator());
  up_cmd->add_option("--robots", up.robots, "robots at the start")->check(CLI::Range(0, 256));
  up_cmd->add_option("--max-steps", up.max_steps, "horizon (0: the paper's)")->check(comap::dds::integer_at_least(0));
  up_cmd->add_option("--episodes", up.episodes,
                     "episodes one after another, the k-th with seed + k (0, the default: until Ctrl-C)")
      ->check(comap::dds::integer_at_least(0));
  up_cmd->add_option("--mode", up.mode, "realtime (the default) or lockstep (for tests and benchmarks)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  up_cmd->add_option("--rate-hz", up.rate_hz, "steps per second in real time")
      ->check(comap::dds::finite_number())
      ->check(CLI::Range(0.1, 1000.0));
  up_cmd->add_option("--out", up_out, "folder for the effective config, the services' logs and the map's state");
  up_cmd->add_flag("--no-restart", up_no_restart, "stop everything when a service exits, instead of restarting it");
  up_cmd->add_option("--max-restarts", up_restart.max_restarts,
                     "restarts of one service within --restart-window before giving up")
      ->check(CLI::Range(0, 1000));
  up_cmd->add_option("--restart-window", up_restart_window_s, "seconds in which --max-restarts count")
      ->check(CLI::Range(1.0, 86400.0));
  up_common.add(up_cmd);

  auto* robot = app.add_subcommand("robot", "add or remove a robot while a run goes on");
  robot->require_subcommand(1);
  DdsOptions robot_dds;
  double robot_timeout = 10.0;
  std::string add_id, add_near, remove_id;
  std::vector<double> add_pose;
  auto* add = robot->add_subcommand("add", "spawn a robot (near another one, at a pose, or anywhere free)");
  add->add_option("--id", add_id, "its id (default: the simulator names it)");
  auto* near_opt = add->add_option("--near", add_near, "spawn within the spawn radius of this robot");
  add->add_option("--pose", add_pose, "x,y,theta in metres and radians")->delimiter(',')->excludes(near_opt);
  auto* remove = robot->add_subcommand("remove", "take a robot out of the fleet");
  remove->add_option("id", remove_id, "the robot's id")->required();
  for (auto* c : {add, remove}) {
    robot_dds.add(c);
    c->add_option("--timeout", robot_timeout, "seconds to wait for the simulator")
        ->check(comap::dds::finite_number())
        ->check(CLI::Range(0.1, 600.0));
  }

  DdsOptions status_dds;
  double status_wait = 1.5;
  auto* status = app.add_subcommand("status", "the services, the episode and the robots on a domain");
  status_dds.add(status);
  status->add_option("--wait", status_wait, "seconds to listen")
      ->check(comap::dds::finite_number())
      ->check(CLI::Range(0.1, 600.0));
  std::vector<std::string> status_expect;
  status->add_option("--expect", status_expect,
                     "a service that must be live (sim, planner, mapping, ...): exit 1 if it is not seen (a health probe)");

  std::vector<std::string> scenes, planners;
  std::string suite, out = "out/eval", local_planner = "fmm";
  int robots = 3, episodes = 1, max_steps = 0, jobs = 1, per_bin = 3;
  std::uint64_t seed = 1;
  auto* eval = app.add_subcommand("eval", "every planner on every scene, the paper's way; writes results and figures");
  auto* scene_opt = eval->add_option("--scene", scenes, scene_help);
  auto* suite_opt =
      eval->add_option("--suite", suite, "gibson-like, mp3d-like or real (the floor plans in ../shared/scenes/real)");
  scene_opt->excludes(suite_opt);
  eval->add_option("--planner", planners, "comma-separated global planners: " + names(planning::global_planner_names()))
      ->required();
  eval->add_option("--robots", robots, "robots per episode")->check(CLI::Range(1, 256));
  eval->add_option("--episodes", episodes, "episodes per scene and planner")->check(CLI::Range(1, 100000));
  eval->add_option("--seed", seed, "seed of the run")->check(comap::dds::seed_validator());
  eval->add_option("--max-steps", max_steps, "horizon (0: the paper's, 5000 or 10000 steps)")
      ->check(comap::dds::integer_at_least(0));
  eval->add_option("--jobs", jobs, "episodes run in parallel")->check(CLI::Range(1, 256));
  eval->add_option("--scenes-per-bin", per_bin, "scenes per size bin in a procedural suite")->check(CLI::Range(1, 1000));
  eval->add_option("--local-planner", local_planner, local_planner_help);
  eval->add_option("--out", out, "output folder");
  eval_common.add(eval);

  std::vector<std::string> plot_files;
  std::string plot_out = "out/figures";
  auto* plot_cmd = app.add_subcommand("plot", "draw the figures of results.json files (and learning logs, *.csv) again");
  plot_cmd->add_option("files", plot_files, "results.json files that comap eval wrote")->required();
  plot_cmd->add_option("--out", plot_out, "folder for the figures (PNG and SVG)");

  Common train_common;
  cli::TrainRequest train;
  train.out = "out/train";
  auto* train_cmd = app.add_subcommand("train", "train the neural planner's policy by PPO (the config's training section)");
  auto* train_out = train_cmd->add_option("--out", train.out, "a new run's directory (checkpoint, model.pt, logs, curves)");
  auto* train_resume = train_cmd->add_option("--resume", train.resume, "continue the run in this directory from its checkpoint");
  train_out->excludes(train_resume);
  train_cmd->add_option("--init", train.init, "a model file the actor starts from, or a run's checkpoint.pt its actor and critic start from (a new run)")->excludes(train_resume);
  bool train_inproc = false;
  auto* train_workers =
      train_cmd->add_option("--workers", train.workers,
                            "collect the rounds by N rollout workers (comap-rollout) over DDS, a learner "
                            "(comap-trainer) updating; the same run as in process")
          ->check(CLI::Range(1, 256))
          ->default_str("none: in process");
  train_cmd->add_flag("--inproc", train_inproc, "collect and learn in this process (the default)")->excludes(train_workers);
  DdsOptions train_dds;
  train_dds.add(train_cmd, "DDS domain of the learner and its workers");
  train_cmd->get_option("--domain")->default_str("a free one in 201..219");
  train_common.add(train_cmd);

  cli::PolicyPush policy_push;
  DdsOptions policy_dds;
  auto* policy_cmd = app.add_subcommand("policy", "the learned planners' policy in a running fleet");
  policy_cmd->require_subcommand(1);
  auto* push_cmd = policy_cmd->add_subcommand(
      "push", "publish a model file on train/policy: each planner running neural plans with it from its next cycle");
  push_cmd->add_option("file", policy_push.file, "model file (models/*.pt, comap train's model.pt)")->required();
  push_cmd->add_option("--version", policy_push.version,
                       "policy version; a planner takes only a newer one than it holds (a model file's own is 0)")
      ->check(CLI::Range(1u, 4294967295u));
  push_cmd->add_option("--wait", policy_push.wait_s, "seconds to wait for a planner, then for its acknowledgement")
      ->check(CLI::Range(0.1, 3600.0));
  policy_dds.add(push_cmd);

  cli::ViewOptions view_options;
  DdsOptions view_dds;
  auto* view_cmd = app.add_subcommand("view", "a live view of a running fleet in the browser (and in Foxglove Studio)");
  view_dds.add(view_cmd);
  view_cmd->add_option("--bind", view_options.bind, "address to listen on (beyond 127.0.0.1, changing the fleet needs a token)");
  view_cmd->add_option("--port", view_options.port, "TCP port of the page and the WebSocket (0: any free one)");
  view_cmd->add_option("--token", view_options.token,
                       "what a client beyond loopback gives (?token=) to add or remove robots; made up when not given");
  view_cmd->add_option("--rate", view_options.rate_hz, "robots and episode per second")->check(CLI::Range(0.2, 50.0));

  CLI11_PARSE(app, argc, argv);
  try {
    // --seed when given, else the config's seed (--config, --set seed=N): its
    // default of 1 must not overwrite a seed the config sets.
    auto seed_of = [](CLI::App* cmd, const Common& common, std::uint64_t given) {
      return cmd->get_option("--seed")->count() ? given : common.load().seed;
    };
    if (*demo) demo_seed = seed_of(demo, demo_common, demo_seed);
    if (*up_cmd) up.seed = seed_of(up_cmd, up_common, up.seed);
    if (*eval) seed = seed_of(eval, eval_common, seed);
    if (*demo)
      return run_demo(demo_common, demo_seed, demo_scene, demo_planner, demo_out, demo_max_steps, demo_inproc, demo_dds,
                      demo->get_option("--domain")->count() > 0);
    if (*up_cmd) {
      up.domain = up_dds.domain;
      up.profile = up_dds.profile;
      up_restart.enabled = !up_no_restart;
      up_restart.window = std::chrono::milliseconds(static_cast<std::int64_t>(up_restart_window_s * 1000));
      return run_up(up_common, up, up_restart, up_out);
    }
    if (*add) return run_robot_add(robot_dds, add_id, add_near, add_pose, robot_timeout);
    if (*remove) return run_robot_remove(robot_dds, remove_id, robot_timeout);
    if (*status) return run_status(status_dds, status_wait, status_expect);
    if (*plot_cmd) return run_plot(plot_files, plot_out);
    if (*view_cmd) {
      view_options.domain = view_dds.domain;
      view_options.profile = view_dds.profile;
      return cli::run_view(view_options);
    }
    if (*push_cmd) {
      policy_push.domain = policy_dds.domain;
      policy_push.profile = policy_dds.profile;
      return cli::run_policy_push(policy_push);
    }
    if (*train_cmd) {
      if (train.resume.empty()) train.config = train_common.load();
      train.overrides = train_common.overrides;
      if (train.workers == 0) return cli::run_train(train);
      std::optional<comap::dds::DomainLease> lease;
      if (train_cmd->get_option("--domain")->count()) train.domain = train_dds.domain;
      else lease.emplace(private_domain()), train.domain = lease->domain();
      train.profile = train_dds.profile;
      return cli::run_train_over_dds(train);
    }
    if (scenes.empty() && suite.empty()) throw Exception(ErrorCode::kInvalidArgument, "comap eval: give --scene or --suite");
    return run_eval(eval_common, scenes, suite, split_commas(planners), robots, episodes, seed, max_steps, jobs,
                    per_bin, local_planner, out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "comap: %s\n", e.what());
    return 1;
  }
}
