#include "comap/referee/rules.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "comap/core/result.hpp"

namespace comap::referee {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

TEST(Horizon, IsThePapersBySceneSize) {
  const EpisodeConfig paper;  // 5000 steps, 10000 over 300 m²
  EXPECT_EQ(horizon_steps(paper, 120.0), 5000);
  EXPECT_EQ(horizon_steps(paper, 300.0), 5000);  // "larger than": 300 m² itself is not large
  EXPECT_EQ(horizon_steps(paper, 300.5), 10000);
  EXPECT_EQ(horizon_steps(paper, 0.0), 5000);
}

TEST(Horizon, FollowsTheConfigAndAGivenMaximumReplacesIt) {
  EpisodeConfig c;
  c.max_steps = 40, c.max_steps_large = 90, c.large_scene_m2 = 50.0;
  EXPECT_EQ(horizon_steps(c, 49.0), 40);
  EXPECT_EQ(horizon_steps(c, 51.0), 90);
  EXPECT_EQ(horizon_steps(c, 51.0, 7), 7);
  EXPECT_EQ(horizon_steps(c, 49.0, 0), 40);  // 0: the config's
  EXPECT_EQ(EpisodeRules::for_scene(c, 51.0).horizon, 90);
}

TEST(Horizon, RefusesBadInputNamingIt) {
  const EpisodeConfig paper;
  EXPECT_THAT([&] { (void)horizon_steps(paper, 10.0, -1); },
              ThrowsMessage<Exception>(HasSubstr("max_steps must be >= 0 (0: the config's), got -1")));
  EXPECT_THAT([&] { (void)horizon_steps(paper, std::numeric_limits<double>::quiet_NaN()); },
              ThrowsMessage<Exception>(HasSubstr("explorable area must be finite")));
  EXPECT_THAT([&] { (void)horizon_steps(paper, -3.0); }, ThrowsMessage<Exception>(HasSubstr("got -3")));
  EpisodeConfig broken;
  broken.max_steps_large = 0;
  EXPECT_THAT([&] { (void)horizon_steps(broken, 500.0); },
              ThrowsMessage<Exception>(HasSubstr("gets a horizon of 0 steps from the config")));
  EXPECT_EQ(horizon_steps(broken, 10.0), 5000);  // the small scenes' horizon is fine
}

TEST(Judge, RunsUntilTheHorizonTruncatesIt) {
  const EpisodeRules rules{3};
  for (int step = 0; step < 3; ++step) {
    EXPECT_FALSE(rules.last_step(step));
    EXPECT_EQ(rules.judge(step), Outcome{}) << step;
  }
  EXPECT_TRUE(rules.last_step(3));
  const Outcome end = rules.judge(3);
  EXPECT_TRUE(end.over());
  EXPECT_TRUE(end.truncated());
  EXPECT_FALSE(end.terminated());
  EXPECT_EQ(end.reason, "horizon");
  EXPECT_EQ(rules.judge(4).ending, Ending::kTruncated);  // past it, too
}

TEST(Judge, IsTerminatedWhenThePlannerFindsNoReachableFrontier) {
  const EpisodeRules rules{100};
  EXPECT_EQ(rules.judge(12, {false, ""}), Outcome{});
  const Outcome end = rules.judge(12, {true, kNoReachableFrontierReason});
  EXPECT_TRUE(end.terminated());
  EXPECT_FALSE(end.truncated());
  EXPECT_EQ(end.reason, "no_reachable_frontier");
}

TEST(Judge, AtTheHorizonThePlannersReportDoesNotCount) {
  // The last observation wants no action, so the planner is not asked: an
  // episode that reaches its horizon is truncated even if the planner was done.
  const EpisodeRules rules{50};
  const Outcome end = rules.judge(50, {true, kNoReachableFrontierReason});
  EXPECT_TRUE(end.truncated());
  EXPECT_EQ(end.reason, "horizon");
}

TEST(Judge, PassesThePlannersReasonOn) {
  EXPECT_EQ(EpisodeRules{10}.judge(2, {true, "every robot lost"}).reason, "every robot lost");
}

TEST(Ending, HasAName) {
  EXPECT_STREQ(to_string(Ending::kRunning), "running");
  EXPECT_STREQ(to_string(Ending::kTerminated), "terminated");
  EXPECT_STREQ(to_string(Ending::kTruncated), "truncated");
  EXPECT_STREQ(to_string(Ending::kStopped), "stopped");
}

TEST(EpisodeSeries, EpisodeKHasSeedBasePlusKAndNumberFirstPlusK) {
  const EpisodeSeries series{7, 20, 3};
  EXPECT_EQ(series.episode(0), (EpisodeSeries::Entry{0, 20, 7}));
  EXPECT_EQ(series.episode(1), (EpisodeSeries::Entry{1, 21, 8}));
  EXPECT_EQ(series.episode(2), (EpisodeSeries::Entry{2, 22, 9}));
  EXPECT_THAT([&] { (void)series.episode(3); },
              ThrowsMessage<Exception>(HasSubstr("no episode k = 3 in a series of 3 episodes")));
  EXPECT_THROW((void)series.episode(-1), Exception);
}

TEST(EpisodeSeries, AnUnboundedSeriesGoesOnUntilTheNumberNoLongerFits) {
  const EpisodeSeries series{1, std::numeric_limits<std::uint32_t>::max() - 1, 0};
  EXPECT_EQ(series.episode(1).number, std::numeric_limits<std::uint32_t>::max());
  EXPECT_THAT([&] { (void)series.episode(2); }, ThrowsMessage<Exception>(HasSubstr("does not fit 32 bits")));
  EXPECT_EQ((EpisodeSeries{5, 0, 0}.episode(1000).seed), 1005u);
}

TEST(EpisodeSeries, ContinuesAfterEveryEpisodeButTheLastAndAStop) {
  const EpisodeSeries three{1, 0, 3};
  const Outcome horizon{Ending::kTruncated, kHorizonReason};
  const Outcome frontier{Ending::kTerminated, kNoReachableFrontierReason};
  const Outcome stopped{Ending::kStopped, kStoppedReason};
  EXPECT_TRUE(three.continues_after(0, horizon));
  EXPECT_TRUE(three.continues_after(1, frontier));
  EXPECT_FALSE(three.continues_after(2, frontier));
  EXPECT_FALSE(three.continues_after(0, stopped));
  const EpisodeSeries endless{1, 0, 0};
  EXPECT_TRUE(endless.continues_after(41, frontier));
  EXPECT_FALSE(endless.continues_after(41, stopped));
  EXPECT_THAT([&] { (void)three.continues_after(1, Outcome{}); },
              ThrowsMessage<Exception>(HasSubstr("still running")));
  EXPECT_THROW((void)three.continues_after(3, horizon), Exception);
}

TEST(EpisodeSeries, ResumedAtALaterEpisodeGivesItTheSeedTheSeriesWouldHave) {
  const EpisodeSeries five{100, 10, 5};
  const EpisodeSeries rest = five.resumed_at(12);
  EXPECT_EQ(rest.episode(0), (EpisodeSeries::Entry{0, 12, 102}));
  EXPECT_EQ(rest.episode(0).seed, five.episode(2).seed);
  EXPECT_EQ(rest.count, 3);
  EXPECT_EQ(rest.episode(2).number, five.episode(4).number);
  // Past the series' end it still runs the one episode it was started for.
  EXPECT_EQ(five.resumed_at(30).count, 1);
  EXPECT_EQ(five.resumed_at(30).episode(0).seed, 120u);
  EXPECT_EQ(EpisodeSeries({1, 0, 0}).resumed_at(9).count, 0);  // endless stays endless
  EXPECT_THAT([&] { (void)five.resumed_at(9); }, ThrowsMessage<Exception>(HasSubstr("before its first, 10")));
}

}  // namespace
}  // namespace comap::referee
