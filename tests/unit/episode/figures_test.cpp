#include "comap/episode/figures.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "comap/core/result.hpp"

namespace comap::episode {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

class Figures : public ::testing::Test {
 protected:
  fs::path dir_ = fs::temp_directory_path() / ("comap_figures_test_" + std::to_string(::getpid()) + "_" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
};

/// The PNG decodes at the expected size and its pixels vary.
void expect_not_blank(const std::string& png, int width, int height) {
  const cv::Mat img = cv::imread(png, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty()) << png;
  EXPECT_EQ(img.cols, width) << png;
  EXPECT_EQ(img.rows, height) << png;
  cv::Scalar mean, stddev;
  cv::meanStdDev(img, mean, stddev);
  EXPECT_GT(stddev[0], 10.0) << png;
  EXPECT_TRUE(fs::exists(fs::path(png).replace_extension(".svg"))) << png;
}

nlohmann::json episode(const std::string& scene, double area, const std::string& planner, std::vector<double> curve) {
  return {{"scene", scene},
          {"scene_area_m2", area},
          {"planner", planner},
          {"steps", static_cast<int>(curve.size()) - 1},
          {"coverage_pct", curve.back()},
          {"coverage_curve", curve}};
}

/// A small results.json of the shape comap eval writes: two Gibson-like scenes, two planners.
nlohmann::json fixed_results() {
  nlohmann::json j;
  j["config"]["episode"]["robots"] = 3;
  j["config"]["eval"] = {
      {"suite", "gibson-like"}, {"planners", {"greedy", "coscan"}}, {"scenes", {"gibson-small:1", "gibson-large:1"}}};
  j["episodes"] = {episode("gibson-small:1", 30.5, "greedy", {0, 20, 45, 70, 90, 99}),
                   episode("gibson-small:1", 30.5, "greedy", {0, 25, 50, 80, 98}),
                   episode("gibson-small:1", 30.5, "coscan", {0, 30, 60, 95, 99.5}),
                   episode("gibson-small:1", 30.5, "coscan", {0, 28, 66, 90, 97, 99}),
                   episode("gibson-large:1", 150.6, "greedy", {0, 10, 20, 35, 50, 62, 75, 88, 95, 99}),
                   episode("gibson-large:1", 150.6, "coscan", {0, 12, 26, 40, 58, 73, 90, 99})};
  return j;
}

TEST_F(Figures, FromAFixedResultsJson) {
  const std::string path = write("results.json", fixed_results().dump(2));
  const EvalFigures f = read_eval_figures(path);
  EXPECT_EQ(f.binning, Binning::kGibson);
  EXPECT_EQ(f.robots, 3);
  EXPECT_THAT(f.planners, ElementsAre("greedy", "coscan"));
  ASSERT_EQ(f.episodes.size(), 6u);
  EXPECT_THAT(f.episodes[1].coverage_curve, ElementsAre(0, 25, 50, 80, 98));
  const auto pngs = write_eval_figures(f, (dir_ / "figures").string());
  EXPECT_THAT(pngs, ElementsAre((dir_ / "figures/gibson-small-1__coverage.png").string(),
                                (dir_ / "figures/gibson-large-1__coverage.png").string(),
                                (dir_ / "figures/gibson-like__steps.png").string()));
  expect_not_blank(pngs[0], 960, 600);
  expect_not_blank(pngs[1], 960, 600);
  expect_not_blank(pngs[2], 1060, 600);  // wider than 960 for three bins' labels
}

TEST_F(Figures, EvalWritesTheCurvesThatPlotReads) {
  EvalSpec spec;
  spec.config.seed = 5;
  spec.scenes = {resolve_scene("gibson-small:1", spec.config)};
  spec.planners = {"greedy", "nearest"};
  spec.episodes = 2;
  spec.max_steps = 50;
  spec.jobs = 2;
  spec.figures_dir = (dir_ / "eval_figures").string();
  const EvalResult result = run_eval(spec);
  write_coverage_figures(spec, result);
  write_results(spec, result, dir_.string());
  const EvalFigures read = read_eval_figures((dir_ / "results.json").string());
  const EvalFigures direct = eval_figures(spec, result);
  ASSERT_EQ(read.episodes.size(), direct.episodes.size());
  for (std::size_t i = 0; i < read.episodes.size(); ++i) {
    ASSERT_EQ(read.episodes[i].coverage_curve.size(), direct.episodes[i].coverage_curve.size());
    for (std::size_t t = 0; t < read.episodes[i].coverage_curve.size(); ++t)
      EXPECT_NEAR(read.episodes[i].coverage_curve[t], direct.episodes[i].coverage_curve[t], 0.005);
    EXPECT_EQ(read.episodes[i].steps, direct.episodes[i].steps);
    EXPECT_EQ(read.episodes[i].planner, direct.episodes[i].planner);
  }
  EXPECT_EQ(read.scenes, direct.scenes);
  for (std::size_t i = 0; i < read.episodes.size(); ++i) {
    ASSERT_TRUE(read.episodes[i].behaviour && direct.episodes[i].behaviour);
    const Behaviour &a = *read.episodes[i].behaviour, &b = *direct.episodes[i].behaviour;
    EXPECT_EQ(a.robot_steps, b.robot_steps);
    EXPECT_EQ(a.idle_robot_steps, b.idle_robot_steps);
    EXPECT_EQ(a.cell_entries, b.cell_entries);
    EXPECT_EQ(a.overlap_entries, b.overlap_entries);
    EXPECT_EQ(a.backtrack_entries, b.backtrack_entries);
    EXPECT_EQ(a.goal_switches, b.goal_switches);
    EXPECT_DOUBLE_EQ(a.path_m, b.path_m);
  }
  expect_not_blank((dir_ / "eval_figures/gibson-small-1__coverage.png").string(), 960, 600);
  expect_not_blank((dir_ / "eval_figures/scenes__steps.png").string(), 960, 600);
  // How the fleets moved, one chart a measure.
  for (const char* m : {"idle", "overlap", "backtracking", "goal-switches"})
    expect_not_blank((dir_ / ("eval_figures/scenes__" + std::string(m) + ".png")).string(), 960, 600);
}

TEST_F(Figures, BadResultsJsonNamesTheFileAndWhatIsWrong) {
  const std::string missing = (dir_ / "none.json").string();
  EXPECT_THAT([&] { read_eval_figures(missing); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("results file '" + missing + "'"), HasSubstr("cannot open"))));
  const std::string empty = write("empty.json", "\n");
  EXPECT_THAT([&] { read_eval_figures(empty); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("'" + empty + "'"), HasSubstr("empty file"))));
  const std::string malformed = write("malformed.json", "{\"episodes\": [");
  EXPECT_THAT([&] { read_eval_figures(malformed); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("'" + malformed + "'"), HasSubstr("not JSON"))));
  const std::string none = write("none_run.json", R"({"config": {}, "episodes": []})");
  EXPECT_THAT([&] { read_eval_figures(none); },
              ThrowsMessage<Exception>(AllOf(HasSubstr(none), HasSubstr("no episodes"))));

  auto j = fixed_results();
  j["episodes"][3].erase("coverage_curve");
  const std::string old = write("old.json", j.dump());
  EXPECT_THAT([&] { read_eval_figures(old); },
              ThrowsMessage<Exception>(AllOf(HasSubstr(old), HasSubstr("episode 3: no 'coverage_curve'"))));
  j = fixed_results();
  j["episodes"][2]["steps"] = "many";
  const std::string typed = write("typed.json", j.dump());
  EXPECT_THAT([&] { read_eval_figures(typed); },
              ThrowsMessage<Exception>(HasSubstr("episode 2: 'steps' missing or not a number")));
  j = fixed_results();
  j["config"]["eval"]["suite"] = 3;
  const std::string suite = write("suite.json", j.dump());
  EXPECT_THAT(
      [&] { read_eval_figures(suite); },
      ThrowsMessage<Exception>(AllOf(HasSubstr(suite), HasSubstr("config.eval: 'suite' missing or not a string"))));
  j = fixed_results();
  j["episodes"][0]["coverage_curve"] = {0, "x"};
  const std::string curve = write("curve.json", j.dump());
  EXPECT_THAT([&] { read_eval_figures(curve); },
              ThrowsMessage<Exception>(HasSubstr("episode 0: 'coverage_curve' is not a non-empty list of numbers")));
}

TEST_F(Figures, APlannerWithNoEpisodesIsNamed) {
  auto j = fixed_results();
  j["config"]["eval"]["planners"].push_back("mtsp");
  const std::string path = write("results.json", j.dump());
  const EvalFigures f = read_eval_figures(path);
  EXPECT_THAT([&] { write_eval_figures(f, (dir_ / "figures").string()); },
              ThrowsMessage<Exception>(
                  AllOf(HasSubstr("results file '" + path + "'"), HasSubstr("planner 'mtsp' has no episodes"))));
  EXPECT_FALSE(fs::exists(dir_ / "figures"));
}

TEST(FileStem, ColonsAndSlashesBecomeDashes) {
  EXPECT_EQ(file_stem("gibson-large:1"), "gibson-large-1");
  EXPECT_EQ(file_stem("a/b:2"), "a-b-2");
}

}  // namespace
}  // namespace comap::episode
