#include "recorder.hpp"

#include <algorithm>

#include "comap/dds/convert.hpp"
#include "comap/dds/topics.hpp"

namespace comap::cli {

namespace t = dds::topics;

Recorder::Recorder(dds::Participant& p, bool realtime)
    : pose_r_(std::make_unique<dds::Reader<msg::RobotPosePubSubType>>(p, t::kPose, t::poses(realtime))),
      goals_r_(std::make_unique<dds::Reader<msg::GoalAssignmentPubSubType>>(
          p, t::kGoals, t::in(t::state_stream(), t::kEveryRobot))),
      planner_r_(std::make_unique<dds::Reader<msg::PlannerStatusPubSubType>>(p, t::kPlannerStatus, t::steps())),
      episode_r_(std::make_unique<dds::Reader<msg::EpisodeStatusPubSubType>>(p, t::kEpisode, t::state_stream())),
      clock_r_(std::make_unique<dds::Reader<msg::SimTickPubSubType>>(p, t::kClock, t::steps())),
      participant_(p),
      sim_(p, "simulator"),
      planner_(p, "planner") {}

// What the services hear is what is recorded: well-formed samples from the
// simulator and the planner they follow (see dds/inbound.hpp).
void Recorder::poll() {
  auto from = [&](dds::Authority& a, const auto& s) { return a.admit(s->info, rejected_, "recorder"); };
  while (auto s = dds::take_checked_sample(*episode_r_, rejected_)) {
    if (!from(sim_, s)) continue;
    auto& e = s->data;
    if (!map_)
      if (auto g = dds::from_msg(e->map_frame(), "sim/episode")) map_.emplace(participant_, "recorder", *g, e->episode());
    coverage_[static_cast<int>(e->step())] = e->coverage_pct();
    status_ = std::move(*e);
  }
  while (auto s = dds::take_checked_sample(*pose_r_, rejected_)) {
    if (!from(sim_, s)) continue;
    auto& p = s->data;
    auto pose = dds::from_msg(p->pose(), "state/pose");
    const RobotId id(p->robot_id());
    const int step = static_cast<int>(p->step());
    auto [it, fresh] = robots_.try_emplace(id);
    episode::RobotRecord& r = it->second;
    if (fresh) {
      r.id = id;
      r.joined_step = step;
    }
    r.trajectory.push_back(*pose);
    r.bumps += p->bumped();
    last_seen_[id] = step;
  }
  while (auto s = dds::take_checked_sample(*clock_r_, rejected_))
    if (from(sim_, s))
        for (const std::string& name : s->data->robots_alive())
        if (std::find(join_order_.begin(), join_order_.end(), RobotId(name)) == join_order_.end())
          join_order_.emplace_back(name);
  while (auto s = dds::take_checked_sample(*goals_r_, rejected_))
    if (from(planner_, s) && s->data->has_goal())
      goals_[{RobotId(s->data->robot_id()), s->data->cycle()}] = Point2{s->data->goal().x(), s->data->goal().y()};
  while (auto s = dds::take_checked_sample(*planner_r_, rejected_))
    if (from(planner_, s)) planner_status_ = std::move(*s->data);
  if (map_) map_->poll(rejected_);  // the map as the services see it: what they refuse, it refuses
}

episode::EpisodeResult Recorder::result(const std::string& planner, std::uint64_t seed) const {
  episode::EpisodeResult r;
  r.planner = planner;
  r.seed = seed;
  if (status_) {
    r.scene = status_->scene();
    r.scene_area_m2 = status_->scene_area_m2();
    r.steps = static_cast<int>(status_->step());
    r.coverage_pct = status_->coverage_pct();
    r.explored_m2 = status_->explored_m2();
    r.terminated_by = status_->done() ? status_->reason() : "running";
  }
  if (planner_status_) {
    r.global_plans = static_cast<int>(planner_status_->plans());
    r.global_plan_ms_mean = planner_status_->plans() ? planner_status_->plan_ms_total() / planner_status_->plans() : 0.0;
    r.goals_given_up = static_cast<int>(planner_status_->goals_given_up());
  }
  for (const auto& [step, cov] : coverage_) r.coverage_curve.push_back(cov);
  for (const RobotId& id : join_order_) {
    if (!robots_.count(id)) continue;  // listed, but none of its poses came
    episode::RobotRecord rec = robots_.at(id);
    if (last_seen_.at(id) < r.steps) rec.left_step = last_seen_.at(id) + 1;
    for (const auto& [key, goal] : goals_)
      if (key.first == id) rec.goals.push_back(goal);  // in cycle order: the map is sorted by (robot, cycle)
    r.robot_records.push_back(std::move(rec));
  }
  std::stable_sort(r.robot_records.begin(), r.robot_records.end(),
                   [](const auto& a, const auto& b) { return a.joined_step < b.joined_step; });
  r.robots = static_cast<int>(r.robot_records.size());
  for (const auto& rec : r.robot_records) r.bumps += rec.bumps;
  return r;
}

}  // namespace comap::cli
