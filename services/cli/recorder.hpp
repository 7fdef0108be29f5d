#pragma once
// Builds an episode's result from what the services publish: trajectories
// and bumps from state/pose, goals from plan/goals, the planner's counts from
// plan/status, coverage per step and the ending from sim/episode, the final
// map from map/updates. `comap demo` writes it exactly as the in-process
// episode writes its own, so the two results.json can be compared.

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "comap/dds/map_replica.hpp"
#include "comap/dds/participant.hpp"
#include "comap/episode/episode.hpp"
#include "comap/msg/mapPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"

namespace comap::cli {

class Recorder final {
 public:
  /// `realtime`: the simulator publishes poses best effort (its real-time mode).
  Recorder(dds::Participant& participant, bool realtime);

  /// Takes whatever came in. Call often: the services do not wait for it.
  void poll();
  /// The last sim/episode sample, once one came.
  const std::optional<msg::EpisodeStatus>& status() const { return status_; }
  bool done() const { return status_ && status_->done(); }
  /// Whether a planner status came in: from then on the planner it came from
  /// is the one followed.
  bool heard_planner() const { return planner_status_.has_value(); }
  /// Whether the planner's status has come up to the episode's last step: it
  /// may arrive after the simulator's end (from another host, or repaired
  /// after a lost packet), and the result's plan counts come from it.
  bool planner_caught_up() const {
    return status_ && planner_status_ && planner_status_->step() >= status_->step();
  }

  /// The result so far (final once done()). `planner` and `seed` are for the record.
  episode::EpisodeResult result(const std::string& planner, std::uint64_t seed) const;
  /// The final map, once the first sim/episode sample gave its frame.
  const OccupancyMap* map() const { return map_ ? &map_->replica().map() : nullptr; }

 private:
  std::unique_ptr<dds::Reader<msg::RobotPosePubSubType>> pose_r_;
  std::unique_ptr<dds::Reader<msg::GoalAssignmentPubSubType>> goals_r_;
  std::unique_ptr<dds::Reader<msg::PlannerStatusPubSubType>> planner_r_;
  std::unique_ptr<dds::Reader<msg::EpisodeStatusPubSubType>> episode_r_;
  std::unique_ptr<dds::Reader<msg::SimTickPubSubType>> clock_r_;
  std::optional<msg::EpisodeStatus> status_;
  std::optional<msg::PlannerStatus> planner_status_;
  dds::Participant& participant_;
  std::optional<dds::MapFollower> map_;
  dds::Rejections rejected_;
  dds::Authority sim_;      // whose episode, clock and poses are recorded
  dds::Authority planner_;  // whose goals and status
  std::map<int, double> coverage_;                      // by step
  std::map<RobotId, episode::RobotRecord> robots_;
  std::map<RobotId, int> last_seen_;                    // step of the latest pose
  std::map<std::pair<RobotId, std::uint32_t>, Point2> goals_;  // (robot, cycle) -> goal
  std::vector<RobotId> join_order_;                     // as sim/clock lists them: the simulator's order
};

}  // namespace comap::cli
