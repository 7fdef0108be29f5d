#include "comap/episode/episode.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "comap/core/result.hpp"
#include "comap/episode/eval.hpp"
#include "comap/sim/scene_generator.hpp"
#include "../sim/office_floor_plan.hpp"

namespace comap::episode {
namespace {

using ::testing::HasSubstr;

EpisodeOptions options(const std::string& planner, std::uint64_t seed = 3) {
  EpisodeOptions o;
  o.global_planner = planner;
  o.config.seed = seed;
  o.config.sim.threads = 1;
  return o;
}

class EveryPlanner : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryPlanner, ExploresASmallSceneToAtLeast95Percent) {
  Episode ep(sim::generate_scene("gibson-small", 2), options(GetParam()));
  const EpisodeResult r = ep.run();
  // A learned planner is held to the episode's rules, not to exploring well:
  // untrained, it may wander to the horizon.
  if (!planning::global_planner_traits(GetParam()).needs_weights) {
    EXPECT_GE(r.coverage_pct, 95.0);
    EXPECT_EQ(r.terminated_by, "no_reachable_frontier");
    EXPECT_LT(r.steps, 5000);
  }
  EXPECT_EQ(r.robots, 3);
  EXPECT_GT(r.global_plans, 0);
  ASSERT_EQ(r.coverage_curve.size(), static_cast<std::size_t>(r.steps) + 1);
  for (std::size_t t = 1; t < r.coverage_curve.size(); ++t) EXPECT_GE(r.coverage_curve[t], r.coverage_curve[t - 1]);
  for (const auto& rec : r.robot_records) {
    EXPECT_EQ(rec.trajectory.size(), static_cast<std::size_t>(r.steps) + 1);
    EXPECT_FALSE(rec.goals.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryPlanner, ::testing::ValuesIn(planning::global_planner_names()));

TEST(Episode, SameSeedGivesIdenticalResults) {
  const Scene scene = sim::generate_scene("gibson-middle", 2);
  EpisodeOptions o = options("coscan", 9);
  o.max_steps = 300;
  const auto a = Episode(scene, o).run();
  const auto b = Episode(scene, o).run();
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.coverage_curve, b.coverage_curve);
  ASSERT_EQ(a.robot_records.size(), b.robot_records.size());
  for (std::size_t i = 0; i < a.robot_records.size(); ++i) {
    EXPECT_EQ(a.robot_records[i].trajectory, b.robot_records[i].trajectory);
    EXPECT_EQ(a.robot_records[i].goals, b.robot_records[i].goals);
  }
  o.config.seed = 10;
  const auto c = Episode(scene, o).run();
  EXPECT_NE(a.robot_records[0].trajectory, c.robot_records[0].trajectory);
}

TEST(Episode, RobotsJoinAndLeaveMidEpisode) {
  EpisodeOptions o = options("greedy");
  o.max_steps = 800;
  Episode ep(sim::generate_scene("gibson-large", 3), o);
  for (int t = 0; t < 30; ++t) ep.step();
  const auto ids = ep.sim().robot_ids();
  ASSERT_EQ(ids.size(), 3u);
  const auto newcomer = ep.add_robot({.near = ids[0]}).value();
  EXPECT_FALSE(ep.goal_of(newcomer).has_value());  // it gets a goal at the next step
  for (int t = 0; t < 26 && !ep.goal_of(newcomer); ++t) ep.step();
  EXPECT_TRUE(ep.goal_of(newcomer).has_value()) << "no goal within a planning cycle";
  RobotId leaving = ids[1];
  for (const auto& id : ids)
    if (ep.goal_of(id)) leaving = id;
  ASSERT_TRUE(ep.goal_of(leaving).has_value());
  ASSERT_TRUE(ep.remove_robot(leaving).ok());
  EXPECT_FALSE(ep.goal_of(leaving).has_value());
  EXPECT_EQ(ep.remove_robot(leaving).error().code, ErrorCode::kNotFound);
  const auto r = ep.run();
  EXPECT_EQ(r.robots, 4);
  int left = 0;
  for (const auto& rec : r.robot_records) left += rec.left_step >= 0;
  EXPECT_EQ(left, 1);
  EXPECT_GE(r.coverage_pct, 80.0);
}

TEST(Episode, TheCoverageItKeepsStepByStepIsTheOneCountedOverTheWholeMap) {
  EpisodeOptions o = options("greedy");
  o.max_steps = 240;
  Episode ep(sim::generate_scene("gibson-large", 3), o);
  for (int t = 0; t < o.max_steps && !ep.done(); ++t) {
    if (t == 60) {
      ASSERT_TRUE(ep.add_robot({.near = ep.sim().robot_ids()[0]}).ok());
    }
    if (t == 150) {
      ASSERT_TRUE(ep.remove_robot(ep.sim().robot_ids()[1]).ok());
    }
    ep.step();
    ASSERT_EQ(ep.result().coverage_curve.back(), ep.coverage_pct()) << "step " << ep.step_count();
  }
  EXPECT_GT(ep.coverage_pct(), 20.0);
}

TEST(Episode, DepthTracedOnlyAsFarAsTheMapperReadsGivesTheSameEpisode) {
  const Scene scene = sim::generate_scene("gibson-middle", 2);
  EpisodeOptions o = options("coscan", 4);
  o.max_steps = 300;
  ASSERT_EQ(o.config.sim.depth_reach, "mapping");  // the default
  const auto cut = Episode(scene, o).run();
  o.config.sim.depth_reach = "camera";
  const auto whole = Episode(scene, o).run();
  EXPECT_EQ(cut.coverage_curve, whole.coverage_curve);
  ASSERT_EQ(cut.robot_records.size(), whole.robot_records.size());
  for (std::size_t i = 0; i < cut.robot_records.size(); ++i) {
    EXPECT_EQ(cut.robot_records[i].trajectory, whole.robot_records[i].trajectory);
    EXPECT_EQ(cut.robot_records[i].goals, whole.robot_records[i].goals);
  }
}

TEST(Episode, ThreeRobotsExploreA54By59MetreOfficeToTheEnd) {
  // Larger than the paper's 48 m map and not square: the map follows the scene.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("comap_office_" + std::to_string(::getpid()));
  const std::string yaml = sim::testing::write_office_plan(dir);
  EpisodeOptions o = options("coscan");
  const Scene scene = resolve_scene(yaml, o.config).build();
  std::filesystem::remove_all(dir);
  Episode ep(scene, o);
  const GridGeometry& g = ep.map().geometry();
  EXPECT_EQ(g, scene.grid);
  EXPECT_GT(g.width, 540);
  EXPECT_GT(g.height, 590);
  const EpisodeResult r = ep.run();
  EXPECT_EQ(r.robots, 3);
  EXPECT_EQ(r.terminated_by, "no_reachable_frontier");
  EXPECT_LT(r.steps, ep.max_steps());
  EXPECT_GE(r.coverage_pct, 90.0);
}

// The behaviour an episode counts adds up with its own records: a robot-step
// per robot per step, the path its trajectories draw.
TEST(Episode, TheBehaviourItCountsAddsUpToItsRecords) {
  const Scene scene = sim::generate_scene("gibson-middle", 2);
  EpisodeOptions o = options("coscan", 9);
  o.max_steps = 300;
  const auto r = Episode(scene, o).run();
  ASSERT_TRUE(r.behaviour);
  const Behaviour& b = *r.behaviour;
  EXPECT_EQ(b.robot_steps, static_cast<long>(r.steps) * r.robots);
  double path = 0;
  for (const auto& rec : r.robot_records)
    for (std::size_t i = 1; i < rec.trajectory.size(); ++i)
      path += (rec.trajectory[i].translation() - rec.trajectory[i - 1].translation()).norm();
  EXPECT_NEAR(b.path_m, path, 1e-6);
  EXPECT_GT(b.cell_entries, static_cast<long>(path / 0.5 / 2));  // most 0.5 m of path enter a new cell
  EXPECT_LE(b.cell_entries, static_cast<long>(path / 0.5 * 1.5) + r.robots);
  EXPECT_GT(b.idle_robot_steps, 0);  // each robot arrives somewhere and looks around
  EXPECT_LT(b.idle_robot_steps, b.robot_steps / 2);
  EXPECT_LE(b.overlap_entries + b.backtrack_entries, 2 * b.cell_entries);
}

TEST(Eval, ResultsJsonFollowsTheSchema) {
  EvalSpec spec;
  spec.config.seed = 4;
  spec.scenes = {resolve_scene("gibson-small:1", spec.config)};
  spec.planners = {"greedy", "coscan"};
  spec.episodes = 2;
  spec.max_steps = 60;
  spec.jobs = 2;
  const auto result = run_eval(spec);
  const std::string dir = std::filesystem::temp_directory_path() / ("comap_eval_test_" + std::to_string(::getpid()));
  const std::string table = write_results(spec, result, dir);
  std::ifstream in(dir + "/results.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("config"));
  EXPECT_EQ(j["config"]["seed"], 4);
  EXPECT_EQ(j["config"]["planning"]["global_period_steps"], 25);
  ASSERT_EQ(j["episodes"].size(), 4u);
  for (const auto& e : j["episodes"]) {
    for (const char* key : {"scene", "planner", "terminated_by"}) EXPECT_TRUE(e[key].is_string()) << key;
    for (const char* key : {"scene_area_m2", "coverage_pct", "global_plan_ms_mean"}) EXPECT_TRUE(e[key].is_number()) << key;
    for (const char* key : {"robots", "seed", "episode", "steps", "bumps"}) EXPECT_TRUE(e[key].is_number_integer()) << key;
    EXPECT_EQ(e["scene"], "gibson-small:1");
    EXPECT_LE(e["steps"].get<int>(), 60);
    ASSERT_TRUE(e["behaviour"].is_object());
    for (const char* key : {"robot_steps", "idle_robot_steps", "cell_entries", "overlap_entries", "backtrack_entries",
                            "goal_switches"})
      EXPECT_TRUE(e["behaviour"][key].is_number_integer()) << key;
    EXPECT_EQ(e["behaviour"]["robot_steps"].get<int>(), e["steps"].get<int>() * e["robots"].get<int>());
  }
  // Episode e starts alike for every planner.
  EXPECT_EQ(j["episodes"][0]["seed"], j["episodes"][2]["seed"]);
  EXPECT_NE(j["episodes"][0]["seed"], j["episodes"][1]["seed"]);
  EXPECT_THAT(table, HasSubstr("| greedy |"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/results.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/table.md"));
  std::ifstream behaviour(dir + "/behaviour.md");
  const std::string text((std::istreambuf_iterator<char>(behaviour)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("| coscan |"));
  EXPECT_THAT(text, HasSubstr("goal switches / 100 steps"));
  std::filesystem::remove_all(dir);
}

TEST(EvalBadInput, NamesWhatIsWrong) {
  const Config c;
  EXPECT_THAT([&] { resolve_scene("gibson-enormous:2", c); },
              ::testing::ThrowsMessage<Exception>(HasSubstr("valid: gibson-small")));
  EXPECT_THAT([&] { resolve_scene("/nonexistent/house.yaml", c); },
              ::testing::ThrowsMessage<Exception>(HasSubstr("'/nonexistent/house.yaml'")));
  EXPECT_THAT([&] { resolve_scene("gibson-small:x1", c); }, ::testing::ThrowsMessage<Exception>(HasSubstr("must be a number")));
  EXPECT_THAT([&] { suite_scenes("kitchens", 1, "/tmp", c); },
              ::testing::ThrowsMessage<Exception>(HasSubstr("valid: gibson-like, mp3d-like, real")));
  EpisodeOptions o;
  o.global_planner = "oracle";
  EXPECT_THAT([&] { Episode(sim::generate_scene("gibson-small", 1), o); },
              ::testing::ThrowsMessage<Exception>(HasSubstr("valid: nearest")));
  o.global_planner = "greedy";
  o.local_planner = "teleport";
  EXPECT_THAT([&] { Episode(sim::generate_scene("gibson-small", 1), o); },
              ::testing::ThrowsMessage<Exception>(HasSubstr("valid: fmm, ompl")));
}

}  // namespace
}  // namespace comap::episode
