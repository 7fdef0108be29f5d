#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"
#include "comap/plot/figures.hpp"
#include "comap/plot/gnuplot.hpp"
#include "comap/plot/learning.hpp"

namespace comap::plot {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

/// A folder of this test's own, removed at the end.
class PlotTest : public ::testing::Test {
 protected:
  fs::path dir_ = fs::temp_directory_path() / ("comap_plot_test_" + std::to_string(::getpid()) + "_" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string stem(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
};

/// The PNG decodes at the expected size, is not blank, and has its SVG beside it.
void expect_figure(const Written& w, int width, int height) {
  const cv::Mat img = cv::imread(w.png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << w.png;
  EXPECT_EQ(img.cols, width);
  EXPECT_EQ(img.rows, height);
  cv::Scalar mean, stddev;
  cv::meanStdDev(img, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 10.0) << w.png << " is (nearly) one colour";
  // Coloured pixels: the series are drawn, not only black axes and text.
  int coloured = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const auto p = img.at<cv::Vec3b>(y, x);
      coloured += std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) > 60;
    }
  EXPECT_GT(coloured, 500) << w.png;
  std::ifstream svg(w.svg);
  const std::string text((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("<svg"));
  EXPECT_THAT(text, HasSubstr("</svg>"));
}

/// A seeded coverage curve that rises to `final_pct` over `steps`.
std::vector<double> curve(Rng& rng, int steps, double final_pct) {
  std::vector<double> c{0.0};
  double v = 0;
  for (int t = 1; t <= steps; ++t) {
    v += rng.uniform(0.0, 2.0 * final_pct / steps);
    c.push_back(std::min(v, final_pct));
  }
  return c;
}

TEST_F(PlotTest, CoverageFigureIsDrawnWithItsSvg) {
  Rng rng(7);
  std::vector<CoverageSeries> series{{"greedy", {curve(rng, 300, 99), curve(rng, 340, 97), curve(rng, 280, 100)}},
                                     {"coscan", {curve(rng, 250, 99.5), curve(rng, 260, 98)}},
                                     {"nearest", {curve(rng, 420, 96)}}};
  const Written w = write_coverage_figure("coverage on gibson-large:1, 3 robots", series, stem("coverage"));
  EXPECT_EQ(w.png, stem("coverage") + ".png");
  expect_figure(w, 960, 600);
  std::ifstream svg(w.svg);
  const std::string text((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  for (const char* label : {"greedy", "coscan", "nearest (1 episode)", "gibson-large:1"})
    EXPECT_THAT(text, HasSubstr(label));
}

TEST_F(PlotTest, BarChartHasErrorBarsAndLeavesEmptyBarsOut) {
  BarChart chart{"time to explore, 3 robots",
                 "steps",
                 {"Small (< 35 m²)", "Middle (35-70 m²)", "Large (> 70 m²)"},
                 {"greedy", "coscan"},
                 {{summarize({140, 150, 135}), summarize({380, 390}), summarize({700, 760})},
                  {summarize({138, 141}), summarize({}), summarize({690, 720, 650})}}};
  const Written w = write_bar_chart(chart, stem("steps"), {800, 500});
  expect_figure(w, 800, 500);
}

TEST(Summarize, MeanAndPopulationStandardDeviation) {
  const BarValue v = summarize({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_EQ(v.n, 8);
  EXPECT_DOUBLE_EQ(v.mean, 5.0);
  EXPECT_DOUBLE_EQ(v.stddev, 2.0);
  EXPECT_EQ(summarize({}).n, 0);
}

TEST_F(PlotTest, LearningCurvesFromALog) {
  std::string csv = "update,return,coverage_pct,steps,policy_loss,value_loss,entropy,kl,lr\n";
  Rng rng(3);
  for (int u = 0; u < 40; ++u)
    csv += std::to_string(u) + "," + std::to_string(-6.0 + u * 0.1 + rng.uniform(-0.5, 0.5)) + "," +
           std::to_string(80.0 + u * 0.4) + "," + std::to_string(900 - u * 8) + "," +
           std::to_string(-0.02 + 0.001 * u) + "," + std::to_string(3.0 / (1 + u)) + "," +
           std::to_string(2.2 - 0.02 * u) + "," + std::to_string(0.01 + rng.uniform(0.0, 0.005)) + ",5e-4\n";
  const LearningLog log = read_learning_log(write("train.csv", csv));
  ASSERT_EQ(log.rows.size(), 40u);
  EXPECT_DOUBLE_EQ(log.rows[10].update, 10);
  EXPECT_DOUBLE_EQ(log.rows[10].steps, 820);
  EXPECT_DOUBLE_EQ(log.rows[10].coverage_pct, 84);
  EXPECT_FALSE(log.has_explained_variance);
  const Written w = write_learning_curves(log, "learning curves", stem("learning"));
  expect_figure(w, 1500, 840);
}

TEST_F(PlotTest, LearningCurvesWithTheCriticsExplainedVariance) {
  std::string csv = "update,return,coverage_pct,steps,policy_loss,value_loss,entropy,kl,explained_variance\n";
  for (int u = 1; u <= 12; ++u)
    csv += std::to_string(u) + ",-8,95,600,-0.01,0.5,7.5,0.003," + std::to_string(-0.2 + 0.05 * u) + "\n";
  const LearningLog log = read_learning_log(write("ev.csv", csv));
  ASSERT_TRUE(log.has_explained_variance);
  EXPECT_DOUBLE_EQ(log.rows[3].explained_variance, 0.0);
  expect_figure(write_learning_curves(log, "with explained variance", stem("learning_ev")), 1500, 840);
  EXPECT_THAT([&] { read_learning_log(write("ev_bad.csv", "update,return,coverage_pct,steps,policy_loss,value_loss,"
                                                          "entropy,kl,explained_variance\n1,1,1,1,1,1,1,1,nan\n")); },
              ThrowsMessage<Exception>(HasSubstr("column 'explained_variance' = 'nan'")));
}

TEST_F(PlotTest, LearningCurvesWithTheGradientCosineEmptyInAnOlderRunsRows) {
  std::string csv = "update,return,coverage_pct,steps,policy_loss,value_loss,entropy,kl,explained_variance,gradient_cosine\n";
  for (int u = 1; u <= 12; ++u)
    csv += std::to_string(u) + ",-8,95,600,-0.01,0.5,7.5,0.003,0.4," + (u <= 4 ? "" : std::to_string(0.1 * (u % 3) - 0.1)) + "\n";
  const LearningLog log = read_learning_log(write("gc.csv", csv));
  ASSERT_TRUE(log.has_gradient_cosine);
  EXPECT_TRUE(std::isnan(log.rows[0].gradient_cosine)) << "an empty cell";
  EXPECT_NEAR(log.rows[6].gradient_cosine, 0.0, 1e-12);  // update 7
  EXPECT_NEAR(log.rows[7].gradient_cosine, 0.1, 1e-12);
  expect_figure(write_learning_curves(log, "with the gradient cosine", stem("learning_gc")), 1500, 840);
  std::string empty_only = "update,return,coverage_pct,steps,policy_loss,value_loss,entropy,kl,gradient_cosine\n";
  for (int u = 1; u <= 3; ++u) empty_only += std::to_string(u) + ",-8,95,600,-0.01,0.5,7.5,0.003,\n";
  expect_figure(write_learning_curves(read_learning_log(write("gc_empty.csv", empty_only)), "empty cosines",
                                      stem("learning_gc_empty")),
                1500, 840);
  EXPECT_THAT([&] { read_learning_log(write("gc_bad.csv", "update,return,coverage_pct,steps,policy_loss,value_loss,"
                                                          "entropy,kl,gradient_cosine\n1,1,1,1,1,1,1,1,x\n")); },
              ThrowsMessage<Exception>(HasSubstr("column 'gradient_cosine' = 'x'")));
  EXPECT_THAT([&] { read_learning_log(write("ev_empty.csv", "update,return,coverage_pct,steps,policy_loss,value_loss,"
                                                            "entropy,kl,explained_variance\n1,1,1,1,1,1,1,1,\n")); },
              ThrowsMessage<Exception>(HasSubstr("column 'explained_variance' = ''")));
}

TEST_F(PlotTest, LearningLogBadInputNamesFileLineAndColumn) {
  const std::string missing = stem("nope.csv");
  EXPECT_THAT([&] { read_learning_log(missing); },
              ThrowsMessage<Exception>(AllOf(HasSubstr("'" + missing + "'"), HasSubstr("cannot open"))));
  const std::string empty = write("empty.csv", "");
  EXPECT_THAT([&] { read_learning_log(empty); },
              ThrowsMessage<Exception>(AllOf(HasSubstr(empty), HasSubstr("empty file"))));
  const std::string no_kl =
      write("no_kl.csv", "update,return,coverage_pct,steps,policy_loss,value_loss,entropy\n1,2,3,4,5,6,7\n");
  EXPECT_THAT([&] { read_learning_log(no_kl); },
              ThrowsMessage<Exception>(AllOf(HasSubstr(no_kl), HasSubstr("line 1: no column 'kl'"))));
  const std::string header = "update,return,coverage_pct,steps,policy_loss,value_loss,entropy,kl\n";
  const std::string bad = write("bad.csv", header + "0,1,2,3,4,5,6,7\n1,-2,abc,3,4,5,6,7\n");
  EXPECT_THAT([&] { read_learning_log(bad); },
              ThrowsMessage<Exception>(AllOf(HasSubstr(bad), HasSubstr("line 3: column 'coverage_pct' = 'abc'"))));
  const std::string nan = write("nan.csv", header + "0,1,2,3,4,5,6,nan\n");
  EXPECT_THAT([&] { read_learning_log(nan); },
              ThrowsMessage<Exception>(HasSubstr("column 'kl' = 'nan': expected a finite")));
  const std::string short_row = write("short.csv", header + "0,1,2\n");
  EXPECT_THAT([&] { read_learning_log(short_row); },
              ThrowsMessage<Exception>(HasSubstr("line 2: 3 fields, the header has 8")));
  const std::string no_rows = write("no_rows.csv", header);
  EXPECT_THAT([&] { read_learning_log(no_rows); }, ThrowsMessage<Exception>(HasSubstr("a header and no rows")));
}

TEST_F(PlotTest, DataItCannotDrawIsRefusedByName) {
  EXPECT_THAT(
      [&] {
        write_coverage_figure("t", {{"coscan", {}}}, stem("c"));
      },
      ThrowsMessage<Exception>(AllOf(HasSubstr("c.png"), HasSubstr("'coscan' has no episodes"))));
  EXPECT_THAT(
      [&] {
        write_coverage_figure("t", {{"greedy", {{}}}}, stem("c"));
      },
      ThrowsMessage<Exception>(HasSubstr("'greedy' has an empty coverage curve")));
  BarChart ragged{"t", "steps", {"a", "b"}, {"greedy"}, {{summarize({1})}}};
  EXPECT_THAT([&] { write_bar_chart(ragged, stem("b")); },
              ThrowsMessage<Exception>(HasSubstr("series 'greedy' has 1 values for 2 groups")));
  BarChart empty{"t", "steps", {"a"}, {"greedy"}, {{summarize({})}}};
  EXPECT_THAT([&] { write_bar_chart(empty, stem("b")); },
              ThrowsMessage<Exception>(HasSubstr("series 'greedy' has no samples")));
  EXPECT_FALSE(fs::exists(stem("c") + ".png"));
}

TEST_F(PlotTest, QuotesSurviveInLabels) {
  EXPECT_EQ(quoted("it's a_b"), "'it''s a_b'");
  const Written w = write_coverage_figure("Bob's house", {{"o'neil", {{0, 50, 100}}}}, stem("quotes"));
  expect_figure(w, 960, 600);
}

/// Restores an environment variable when the test ends.
struct ScopedEnv {
  const char* name;
  std::string old;
  bool had;
  ScopedEnv(const char* n, const char* value) : name(n), had(std::getenv(n) != nullptr) {
    if (had) old = std::getenv(n);
    ::setenv(n, value, 1);
  }
  ~ScopedEnv() { had ? ::setenv(name, old.c_str(), 1) : ::unsetenv(name); }
};

TEST_F(PlotTest, AMissingGnuplotSaysWhichPackageToInstall) {
  ScopedEnv env("COMAP_GNUPLOT", "/nonexistent/gnuplot");
  EXPECT_THAT(
      [&] {
        write_coverage_figure("t", {{"greedy", {{0, 50}}}}, stem("c"));
      },
      ThrowsMessage<Exception>(
          AllOf(HasSubstr("cannot run '/nonexistent/gnuplot'"), HasSubstr("No such file"), HasSubstr("gnuplot-nox"))));
}

TEST_F(PlotTest, AGnuplotErrorIsQuoted) {
  EXPECT_THAT([&] { run_gnuplot("plot $nodata using 1:2\n", "test figure"); },
              ThrowsMessage<Exception>(
                  AllOf(HasSubstr("test figure: 'gnuplot' failed with exit status"), HasSubstr("nodata"))));
}

}  // namespace
}  // namespace comap::plot
