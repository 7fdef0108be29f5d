#pragma once
// The lockstep step barrier: when a step of the simulator may proceed, and
// with which actions. Step t's observations go out; then the step waits for
// the map of step t and, from the planner, its status of step t and an
// action of step t for every robot observed at t. When that is all in, or
// the planner says it is done, or at the last step (the horizon: no action
// follows) once the map is in, the step is complete; at the deadline it
// proceeds without what is missing, and a robot without an action stops.
//
// A state machine fed by events, with no clock and no thread of its own:
// the caller feeds the time (or says the timeout elapsed), so the same
// events give the same decisions, in a unit test as in comap-sim. Not
// thread-safe: one caller (the simulator's loop) feeds it.
//
// It also keeps the rules for what is taken as an answer at all, in both
// modes: only the episode and the step in play (an action for a step that
// is over would replace the robot's action of this step; one for a step to
// come cannot be an answer), never an older action over a newer one, and
// only for robots in the fleet.

#include <chrono>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "comap/core/action.hpp"
#include "comap/core/ids.hpp"
#include "comap/referee/rules.hpp"

namespace comap::referee {

using TimePoint = std::chrono::steady_clock::time_point;

/// Whether an input was taken, and if not, why.
enum class Admission {
  kTaken,
  kPastEpisode,    ///< for an episode that is over: a late answer, no fault of the sender
  kFutureEpisode,  ///< for an episode not begun: the sender is wrong
  kUnknownRobot,   ///< an action for a robot not in the fleet
  kFutureStep,     ///< for a step not observed yet: it cannot be an answer
  kStale,          ///< an action older than the one the robot already has
};

/// "taken", "past_episode", "future_episode", "unknown_robot", "future_step", "stale".
const char* to_string(Admission admission);

struct Verdict {
  Admission admission{Admission::kTaken};
  std::string why;  ///< for a refusal, what a log line says: "episode 4", "step 7 is in play", ...

  bool taken() const { return admission == Admission::kTaken; }
};

class StepBarrier final {
 public:
  /// Lockstep waits for the answers of each step; real time never waits
  /// (the caller's tick paces the steps) and steps each robot with its
  /// latest action, whatever step it was for.
  enum class Mode { kLockstep, kRealtime };
  /// kIdle: nothing observed yet in the episode; kWaiting: step t's
  /// observations are out and answers are due; kComplete: all is in (or, in
  /// real time, the step's observations are out); kTimedOut: the deadline
  /// passed first.
  enum class Phase { kIdle, kWaiting, kComplete, kTimedOut };
  /// What a step that is not complete still waits for: the map first, then
  /// the planner (its status or an action).
  enum class Missing { kNothing, kMap, kPlanner };

  /// The barrier of episode `episode` for a fleet of `fleet` at its start.
  /// Throws comap::Exception for a negative timeout or a robot listed twice.
  StepBarrier(std::uint32_t episode, Mode mode, std::chrono::steady_clock::duration timeout,
              const std::vector<RobotId>& fleet = {});

  // --- the fleet ---
  /// A robot joined between or during steps. It is not waited for before
  /// the next observations show it; until it has an action it stops.
  /// Throws comap::Exception if it is in the fleet already.
  void robot_joined(const RobotId& robot);
  /// A robot left: its action goes and the step no longer waits for it.
  /// False if it was not in the fleet.
  bool robot_left(const RobotId& robot);

  // --- the step ---
  /// Step `step`'s observations are out at `now` (its deadline is now +
  /// timeout); `last`: the horizon's step, where only its map is waited for.
  /// Throws comap::Exception unless `step` is after the step in play.
  void observations_published(int step, bool last, TimePoint now);
  /// The map of `step` is in (the replica's step; earlier steps change nothing).
  void map_received(int step);
  /// The planner's status of `step` in `episode`. Taken for a step up to the
  /// one in play; only that step's report counts (done(), planner_report()).
  Verdict planner_status(std::uint32_t episode, int step, const PlannerReport& report);
  /// The planner's action for `robot` at `step` in `episode`. Taken for a
  /// robot in the fleet, a step up to the one in play and no older than the
  /// robot's last action; one of the same step replaces it.
  Verdict action(std::uint32_t episode, const RobotId& robot, int step, Action action);
  /// The time is `now`: past the deadline, a step still waiting times out.
  void time_now(TimePoint now);
  /// The caller's own timer for this step ran out: a step still waiting times out.
  void timeout_elapsed();

  // --- what it says ---
  std::uint32_t episode() const { return episode_; }
  /// The step in play; -1 before the first observations.
  int step() const { return step_; }
  Phase phase() const { return phase_; }
  /// Whether the step may proceed (complete or timed out).
  bool may_proceed() const { return phase_ == Phase::kComplete || phase_ == Phase::kTimedOut; }
  /// Whether the map of the step in play is in: its coverage can be measured.
  bool map_in() const { return step_ >= 0 && map_step_ >= step_; }
  Missing missing() const;
  /// When the step in play times out (the observations' time + timeout).
  TimePoint deadline() const { return deadline_; }
  /// The planner's report of the step in play (not done if it sent none).
  const PlannerReport& planner_report() const { return report_; }
  /// The fleet, in id order.
  std::vector<RobotId> fleet() const { return {fleet_.begin(), fleet_.end()}; }
  /// Every robot in the fleet with its action for the step in play
  /// (lockstep) or its latest action (real time); kStop for one without.
  std::map<RobotId, Action> actions() const;
  /// The robots that stop for lack of an action (see actions()), in id order.
  std::vector<RobotId> without_action() const;

 private:
  void settle();  // kWaiting -> kComplete once all is in
  bool complete() const;
  bool has_action(const RobotId& robot) const;

  std::uint32_t episode_;
  Mode mode_;
  std::chrono::steady_clock::duration timeout_;
  std::set<RobotId> fleet_;
  std::set<RobotId> awaited_;  // observed at the step in play and still in the fleet
  std::map<RobotId, std::pair<int, Action>> latest_;  // robot -> the step it was for, the action
  Phase phase_{Phase::kIdle};
  int step_{-1};
  bool last_{false};
  int map_step_{-1};
  int planner_step_{-1};
  PlannerReport report_;
  TimePoint deadline_{};
};

}  // namespace comap::referee
