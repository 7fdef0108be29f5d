#include "comap/referee/step_barrier.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <vector>

#include "comap/core/result.hpp"

namespace comap::referee {
namespace {

using namespace std::chrono_literals;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using Phase = StepBarrier::Phase;
using Missing = StepBarrier::Missing;

const RobotId a{"a"}, b{"b"}, c{"c"};
const TimePoint t0{};  // the tests' own time: no clock is read
constexpr std::uint32_t kEpisode = 4;

StepBarrier lockstep(std::vector<RobotId> fleet = {a, b}) {
  return StepBarrier(kEpisode, StepBarrier::Mode::kLockstep, 10s, fleet);
}

TEST(StepBarrier, IsIdleUntilTheFirstObservations) {
  StepBarrier s = lockstep();
  EXPECT_EQ(s.phase(), Phase::kIdle);
  EXPECT_EQ(s.step(), -1);
  EXPECT_FALSE(s.may_proceed());
  EXPECT_EQ(s.missing(), Missing::kNothing);
  // Nothing is in play: any step is one to come.
  EXPECT_EQ(s.action(kEpisode, a, 0, Action::kMoveForward).admission, Admission::kFutureStep);
}

TEST(StepBarrier, AStepWaitsForItsMapThenThePlannersStatusAndAnActionForEveryRobot) {
  StepBarrier s = lockstep();
  s.observations_published(0, false, t0);
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  EXPECT_EQ(s.missing(), Missing::kMap);
  EXPECT_FALSE(s.map_in());
  s.map_received(0);
  EXPECT_TRUE(s.map_in());  // its coverage can be measured while the planner decides
  EXPECT_EQ(s.missing(), Missing::kPlanner);
  EXPECT_TRUE(s.action(kEpisode, a, 0, Action::kMoveForward).taken());
  EXPECT_TRUE(s.planner_status(kEpisode, 0, {}).taken());
  EXPECT_EQ(s.phase(), Phase::kWaiting);  // b has no action yet
  EXPECT_THAT(s.without_action(), ElementsAre(b));
  EXPECT_TRUE(s.action(kEpisode, b, 0, Action::kTurnLeft).taken());
  EXPECT_EQ(s.phase(), Phase::kComplete);
  EXPECT_TRUE(s.may_proceed());
  EXPECT_EQ(s.missing(), Missing::kNothing);
  EXPECT_EQ(s.actions(), (std::map<RobotId, Action>{{a, Action::kMoveForward}, {b, Action::kTurnLeft}}));
  EXPECT_TRUE(s.without_action().empty());
  EXPECT_FALSE(s.planner_report().done);
}

TEST(StepBarrier, TheMapIsWaitedForEvenWhenThePlannerHasAnswered) {
  StepBarrier s = lockstep({a});
  s.observations_published(0, false, t0);
  s.map_received(0);
  s.action(kEpisode, a, 0, Action::kMoveForward);
  s.planner_status(kEpisode, 0, {});
  ASSERT_EQ(s.phase(), Phase::kComplete);
  s.observations_published(1, false, t0 + 1s);
  s.action(kEpisode, a, 1, Action::kMoveForward);
  s.planner_status(kEpisode, 1, {});
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  EXPECT_EQ(s.missing(), Missing::kMap);
  s.map_received(0);  // an old map changes nothing
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  s.map_received(1);
  EXPECT_EQ(s.phase(), Phase::kComplete);
}

TEST(StepBarrier, TheOrderOfAStepsInputsDoesNotChangeTheDecision) {
  using Event = std::function<void(StepBarrier&)>;
  std::vector<Event> events = {
      [](StepBarrier& s) { s.map_received(0); },
      [](StepBarrier& s) { s.planner_status(kEpisode, 0, {}); },
      [](StepBarrier& s) { s.action(kEpisode, a, 0, Action::kTurnRight); },
      [](StepBarrier& s) { s.action(kEpisode, b, 0, Action::kMoveForward); },
  };
  std::vector<int> order = {0, 1, 2, 3};
  int permutations = 0;
  do {
    StepBarrier s = lockstep();
    s.observations_published(0, false, t0);
    for (std::size_t i = 0; i < order.size(); ++i) {
      EXPECT_EQ(s.phase(), Phase::kWaiting);  // complete only with the last of them
      events[static_cast<std::size_t>(order[i])](s);
    }
    EXPECT_EQ(s.phase(), Phase::kComplete);
    EXPECT_EQ(s.actions(), (std::map<RobotId, Action>{{a, Action::kTurnRight}, {b, Action::kMoveForward}}));
    ++permutations;
  } while (std::next_permutation(order.begin(), order.end()));
  EXPECT_EQ(permutations, 24);
}

TEST(StepBarrier, TheLastStepWaitsForItsMapOnly) {
  StepBarrier s = lockstep();
  s.observations_published(0, true, t0);
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  s.map_received(0);
  EXPECT_EQ(s.phase(), Phase::kComplete);
}

TEST(StepBarrier, APlannerThatIsDoneCompletesTheStepWithoutActions) {
  StepBarrier s = lockstep();
  s.observations_published(0, false, t0);
  s.map_received(0);
  s.planner_status(kEpisode, 0, {true, kNoReachableFrontierReason});
  EXPECT_EQ(s.phase(), Phase::kComplete);
  EXPECT_TRUE(s.planner_report().done);
  EXPECT_EQ(s.planner_report().reason, "no_reachable_frontier");
  EXPECT_EQ(EpisodeRules{100}.judge(s.step(), s.planner_report()).ending, Ending::kTerminated);
}

TEST(StepBarrier, OnlyTheStepInPlayCountsFromThePlanner) {
  StepBarrier s = lockstep({a});
  s.observations_published(0, false, t0);
  s.map_received(0);
  s.action(kEpisode, a, 0, Action::kMoveForward);
  s.planner_status(kEpisode, 0, {});
  s.observations_published(1, false, t0 + 1s);
  s.map_received(1);
  s.action(kEpisode, a, 1, Action::kMoveForward);
  // A late status of step 0, "done" even, is taken but answers nothing now.
  EXPECT_TRUE(s.planner_status(kEpisode, 0, {true, kNoReachableFrontierReason}).taken());
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  EXPECT_FALSE(s.planner_report().done);
  s.planner_status(kEpisode, 1, {});
  EXPECT_EQ(s.phase(), Phase::kComplete);
}

TEST(StepBarrier, AnActionOfAnEarlierStepIsNoAnswerInLockstep) {
  StepBarrier s = lockstep({a});
  s.observations_published(0, false, t0);
  s.action(kEpisode, a, 0, Action::kTurnLeft);
  s.observations_published(1, false, t0 + 1s);
  s.map_received(1);
  s.planner_status(kEpisode, 1, {});
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  EXPECT_EQ(s.actions().at(a), Action::kStop);
  EXPECT_THAT(s.without_action(), ElementsAre(a));
}

TEST(StepBarrier, AtTheDeadlineTheStepProceedsAndRobotsWithoutAnActionStop) {
  StepBarrier s = lockstep({a, b, c});
  s.observations_published(3, false, t0 + 100s);
  EXPECT_EQ(s.deadline(), t0 + 110s);
  s.map_received(3);
  s.planner_status(kEpisode, 3, {});
  s.action(kEpisode, b, 3, Action::kMoveForward);
  s.time_now(t0 + 110s);  // at the deadline it still waits
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  s.time_now(t0 + 110s + 1ns);
  EXPECT_EQ(s.phase(), Phase::kTimedOut);
  EXPECT_TRUE(s.may_proceed());
  EXPECT_EQ(s.missing(), Missing::kPlanner);
  EXPECT_THAT(s.without_action(), ElementsAre(a, c));
  EXPECT_EQ(s.actions(),
            (std::map<RobotId, Action>{{a, Action::kStop}, {b, Action::kMoveForward}, {c, Action::kStop}}));
}

TEST(StepBarrier, ATimeoutEventEndsTheWaitAndSaysTheMapWasMissing) {
  StepBarrier s = lockstep();
  s.observations_published(0, false, t0);
  s.timeout_elapsed();
  EXPECT_EQ(s.phase(), Phase::kTimedOut);
  EXPECT_EQ(s.missing(), Missing::kMap);
  EXPECT_THAT(s.without_action(), ElementsAre(a, b));
  // A step that timed out stays timed out; the next one waits again.
  s.map_received(0);
  EXPECT_EQ(s.phase(), Phase::kTimedOut);
  s.observations_published(1, false, t0 + 20s);
  EXPECT_EQ(s.phase(), Phase::kWaiting);
}

TEST(StepBarrier, TimeAndTimeoutsDoNotTouchACompleteStep) {
  StepBarrier s = lockstep({});
  s.observations_published(0, false, t0);
  s.map_received(0);
  s.planner_status(kEpisode, 0, {});
  ASSERT_EQ(s.phase(), Phase::kComplete);  // no robot to wait for
  s.time_now(t0 + 1h);
  s.timeout_elapsed();
  EXPECT_EQ(s.phase(), Phase::kComplete);
}

TEST(StepBarrier, RefusesInputsOfOtherEpisodesAndStepsToComeSayingWhy) {
  StepBarrier s = lockstep();
  s.observations_published(5, false, t0);
  EXPECT_EQ(s.action(kEpisode - 1, a, 5, Action::kMoveForward).admission, Admission::kPastEpisode);
  const Verdict future = s.action(kEpisode + 1, a, 0, Action::kMoveForward);
  EXPECT_EQ(future.admission, Admission::kFutureEpisode);
  EXPECT_EQ(future.why, "episode 5");
  const Verdict ahead = s.action(kEpisode, a, 6, Action::kMoveForward);
  EXPECT_EQ(ahead.admission, Admission::kFutureStep);
  EXPECT_EQ(ahead.why, "step 5 is in play");
  const Verdict stranger = s.action(kEpisode, c, 5, Action::kMoveForward);
  EXPECT_EQ(stranger.admission, Admission::kUnknownRobot);
  EXPECT_EQ(stranger.why, "no such robot");
  EXPECT_EQ(s.planner_status(kEpisode - 1, 5, {true, "x"}).admission, Admission::kPastEpisode);
  EXPECT_EQ(s.planner_status(kEpisode + 1, 5, {}).admission, Admission::kFutureEpisode);
  EXPECT_EQ(s.planner_status(kEpisode, 6, {true, "x"}).admission, Admission::kFutureStep);
  EXPECT_FALSE(s.planner_report().done);  // none of them counted
  EXPECT_THAT(s.without_action(), ElementsAre(a, b));
}

TEST(StepBarrier, AnOlderActionNeverReplacesANewerOneAndOneOfTheSameStepDoes) {
  StepBarrier s = lockstep({a});
  s.observations_published(0, false, t0);
  s.observations_published(1, false, t0);
  EXPECT_TRUE(s.action(kEpisode, a, 1, Action::kTurnLeft).taken());
  const Verdict old = s.action(kEpisode, a, 0, Action::kMoveForward);
  EXPECT_EQ(old.admission, Admission::kStale);
  EXPECT_EQ(old.why, "an action for step 1 came first");
  EXPECT_TRUE(s.action(kEpisode, a, 1, Action::kTurnRight).taken());
  EXPECT_EQ(s.actions().at(a), Action::kTurnRight);
}

TEST(StepBarrier, ARobotThatLeavesIsNoLongerWaitedForAndLosesItsAction) {
  StepBarrier s = lockstep();
  s.observations_published(0, false, t0);
  s.map_received(0);
  s.planner_status(kEpisode, 0, {});
  s.action(kEpisode, a, 0, Action::kMoveForward);
  s.action(kEpisode, b, 0, Action::kMoveForward);
  s.observations_published(1, false, t0 + 1s);
  s.map_received(1);
  s.planner_status(kEpisode, 1, {});
  s.action(kEpisode, a, 1, Action::kMoveForward);
  EXPECT_EQ(s.phase(), Phase::kWaiting);
  EXPECT_TRUE(s.robot_left(b));
  EXPECT_EQ(s.phase(), Phase::kComplete);
  EXPECT_EQ(s.actions(), (std::map<RobotId, Action>{{a, Action::kMoveForward}}));
  EXPECT_EQ(s.action(kEpisode, b, 1, Action::kMoveForward).admission, Admission::kUnknownRobot);
  EXPECT_FALSE(s.robot_left(b));
  EXPECT_THAT(s.fleet(), ElementsAre(a));
}

TEST(StepBarrier, ARobotThatJoinsDuringAStepStopsAndIsWaitedForFromTheNextObservations) {
  StepBarrier s = lockstep({a});
  s.observations_published(0, false, t0);
  s.map_received(0);
  s.robot_joined(b);  // not in step 0's observations: the planner cannot have answered for it
  s.planner_status(kEpisode, 0, {});
  s.action(kEpisode, a, 0, Action::kMoveForward);
  EXPECT_EQ(s.phase(), Phase::kComplete);
  EXPECT_EQ(s.actions(), (std::map<RobotId, Action>{{a, Action::kMoveForward}, {b, Action::kStop}}));
  s.observations_published(1, false, t0 + 1s);
  s.map_received(1);
  s.planner_status(kEpisode, 1, {});
  s.action(kEpisode, a, 1, Action::kMoveForward);
  EXPECT_EQ(s.phase(), Phase::kWaiting);  // now b is
  s.action(kEpisode, b, 1, Action::kTurnLeft);
  EXPECT_EQ(s.phase(), Phase::kComplete);
  EXPECT_THAT([&] { s.robot_joined(b); }, ThrowsMessage<Exception>(HasSubstr("robot 'b' is in the fleet already")));
}

TEST(StepBarrier, InRealTimeNothingIsWaitedForAndEachRobotKeepsItsLatestAction) {
  StepBarrier s(kEpisode, StepBarrier::Mode::kRealtime, 10s, {a, b});
  s.observations_published(0, false, t0);
  EXPECT_EQ(s.phase(), Phase::kComplete);
  s.action(kEpisode, a, 0, Action::kMoveForward);
  s.observations_published(1, false, t0 + 200ms);
  EXPECT_TRUE(s.may_proceed());
  // a's action of step 0 still drives it; b never had one.
  EXPECT_EQ(s.actions(), (std::map<RobotId, Action>{{a, Action::kMoveForward}, {b, Action::kStop}}));
  EXPECT_THAT(s.without_action(), ElementsAre(b));
  // The same admission rules hold.
  EXPECT_EQ(s.action(kEpisode, a, 2, Action::kTurnLeft).admission, Admission::kFutureStep);
  s.planner_status(kEpisode, 1, {true, kNoReachableFrontierReason});
  EXPECT_TRUE(s.planner_report().done);
}

TEST(StepBarrier, RefusesMisuse) {
  EXPECT_THAT([] { StepBarrier(0, StepBarrier::Mode::kLockstep, -1s); },
              ThrowsMessage<Exception>(HasSubstr("timeout must be >= 0")));
  EXPECT_THAT([] { StepBarrier(0, StepBarrier::Mode::kLockstep, 1s, {a, a}); },
              ThrowsMessage<Exception>(HasSubstr("'a' is in the fleet already")));
  StepBarrier s = lockstep();
  s.observations_published(2, false, t0);
  EXPECT_THAT([&] { s.observations_published(2, false, t0); },
              ThrowsMessage<Exception>(HasSubstr("observations of step 2 after those of step 2")));
}

TEST(Admission, HasAName) {
  EXPECT_STREQ(to_string(Admission::kTaken), "taken");
  EXPECT_STREQ(to_string(Admission::kStale), "stale");
  EXPECT_STREQ(to_string(Admission::kFutureStep), "future_step");
}

}  // namespace
}  // namespace comap::referee
