#include "comap/referee/step_barrier.hpp"

#include <algorithm>

#include "comap/core/result.hpp"

namespace comap::referee {

const char* to_string(Admission admission) {
  switch (admission) {
    case Admission::kTaken: return "taken";
    case Admission::kPastEpisode: return "past_episode";
    case Admission::kFutureEpisode: return "future_episode";
    case Admission::kUnknownRobot: return "unknown_robot";
    case Admission::kFutureStep: return "future_step";
    case Admission::kStale: return "stale";
  }
  return "invalid";
}

StepBarrier::StepBarrier(std::uint32_t episode, Mode mode, std::chrono::steady_clock::duration timeout,
                         const std::vector<RobotId>& fleet)
    : episode_(episode), mode_(mode), timeout_(timeout) {
  if (timeout < std::chrono::steady_clock::duration::zero())
    throw Exception(ErrorCode::kInvalidArgument, "step barrier: the timeout must be >= 0, got " +
                                                     std::to_string(std::chrono::duration<double>(timeout).count()) +
                                                     " s");
  for (const RobotId& r : fleet) robot_joined(r);
}

void StepBarrier::robot_joined(const RobotId& robot) {
  if (!fleet_.insert(robot).second)
    throw Exception(ErrorCode::kAlreadyExists, "step barrier: robot '" + robot.str() + "' is in the fleet already");
}

bool StepBarrier::robot_left(const RobotId& robot) {
  if (!fleet_.erase(robot)) return false;
  awaited_.erase(robot);
  latest_.erase(robot);
  settle();
  return true;
}

void StepBarrier::observations_published(int step, bool last, TimePoint now) {
  if (step <= step_)
    throw Exception(ErrorCode::kFailedPrecondition, "step barrier: observations of step " + std::to_string(step) +
                                                        " after those of step " + std::to_string(step_));
  step_ = step;
  last_ = last;
  deadline_ = now + timeout_;
  awaited_ = fleet_;
  report_ = {};
  phase_ = mode_ == Mode::kRealtime ? Phase::kComplete : Phase::kWaiting;
  settle();
}

void StepBarrier::map_received(int step) {
  map_step_ = std::max(map_step_, step);
  settle();
}

Verdict StepBarrier::planner_status(std::uint32_t episode, int step, const PlannerReport& report) {
  if (episode < episode_) return {Admission::kPastEpisode, "episode " + std::to_string(episode)};
  if (episode > episode_) return {Admission::kFutureEpisode, "episode " + std::to_string(episode)};
  if (step > step_) return {Admission::kFutureStep, "step " + std::to_string(step_) + " is in play"};
  planner_step_ = std::max(planner_step_, step);
  // Only the step in play's report ends it: a late "done" of an earlier
  // step is an answer to a map that has grown since.
  if (step == step_ && report.done) report_ = report;
  settle();
  return {};
}

Verdict StepBarrier::action(std::uint32_t episode, const RobotId& robot, int step, Action action) {
  if (episode < episode_) return {Admission::kPastEpisode, "episode " + std::to_string(episode)};
  if (episode > episode_) return {Admission::kFutureEpisode, "episode " + std::to_string(episode)};
  if (!fleet_.count(robot)) return {Admission::kUnknownRobot, "no such robot"};
  if (step > step_) return {Admission::kFutureStep, "step " + std::to_string(step_) + " is in play"};
  if (auto it = latest_.find(robot); it != latest_.end() && step < it->second.first)
    return {Admission::kStale, "an action for step " + std::to_string(it->second.first) + " came first"};
  latest_[robot] = {step, action};
  settle();
  return {};
}

void StepBarrier::time_now(TimePoint now) {
  if (phase_ == Phase::kWaiting && now > deadline_) phase_ = Phase::kTimedOut;
}

void StepBarrier::timeout_elapsed() {
  if (phase_ == Phase::kWaiting) phase_ = Phase::kTimedOut;
}

StepBarrier::Missing StepBarrier::missing() const {
  if (step_ < 0 || complete()) return Missing::kNothing;
  return map_in() ? Missing::kPlanner : Missing::kMap;
}

bool StepBarrier::has_action(const RobotId& robot) const {
  auto it = latest_.find(robot);
  return it != latest_.end() && (mode_ == Mode::kRealtime || it->second.first == step_);
}

std::map<RobotId, Action> StepBarrier::actions() const {
  std::map<RobotId, Action> out;
  for (const RobotId& r : fleet_) out[r] = has_action(r) ? latest_.at(r).second : Action::kStop;
  return out;
}

std::vector<RobotId> StepBarrier::without_action() const {
  std::vector<RobotId> out;
  for (const RobotId& r : fleet_)
    if (!has_action(r)) out.push_back(r);
  return out;
}

bool StepBarrier::complete() const {
  if (!map_in()) return false;
  if (last_) return true;
  if (planner_step_ < step_) return false;
  if (report_.done) return true;
  return std::all_of(awaited_.begin(), awaited_.end(), [&](const RobotId& r) { return has_action(r); });
}

void StepBarrier::settle() {
  if (phase_ == Phase::kWaiting && complete()) phase_ = Phase::kComplete;
}

}  // namespace comap::referee
