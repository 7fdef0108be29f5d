#pragma once
// A copy of the fused map kept from map/updates and map/snapshot: what the
// planner plans on, what the simulator measures coverage on, what viewers
// draw. Patches apply in version order; a gap (a lost patch, a late join, a
// restarted mapping service) waits for the next snapshot, which replaces
// the copy whole.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/occupancy_map.hpp"
#include "comap/core/result.hpp"
#include "comap/dds/inbound.hpp"
#include "comap/dds/participant.hpp"
#include "comap/msg/map.h"
#include "comap/msg/mapPubSubTypes.h"

namespace comap::dds {

class MapReplica final {
 public:
  explicit MapReplica(const GridGeometry& geometry) : map_(geometry) {}

  /// Applies the patch if it is the next version (or the first one seen,
  /// version 1); a later version is refused until a snapshot fills the gap.
  Result<void> apply(const msg::MapPatch& patch);
  /// Replaces the map if the snapshot is newer than what is held.
  Result<void> apply(const msg::MapSnapshot& snapshot);

  const OccupancyMap& map() const { return map_; }
  std::uint32_t version() const { return version_; }
  /// The step of the last patch or snapshot applied; -1 before any.
  int step() const { return step_; }
  /// The episode of the last patch or snapshot applied.
  std::uint32_t episode() const { return episode_; }
  /// True when a patch came whose predecessor never did.
  bool waiting_for_snapshot() const { return gap_; }

 private:
  OccupancyMap map_;
  std::uint32_t version_{0};
  std::uint32_t episode_{0};
  int step_{-1};
  bool gap_{false};
};

/// A replica kept from the map topics: it takes patches and snapshots of
/// one episode and, on a gap or while it holds nothing yet, asks the mapping
/// services for a snapshot on map/resync (at most twice a second).
class MapFollower final {
 public:
  MapFollower(Participant& participant, const std::string& name, const GridGeometry& geometry,
              std::uint32_t episode);
  ~MapFollower();

  /// Takes what came in; what is refused (malformed, or does not apply) is counted in `rejected`.
  void poll(Rejections& rejected);
  /// The map of `step` is due (a lockstep step waits for it). If it is not
  /// there half a second later, the follower asks for a snapshot: the patch
  /// may have gone to a reader that had not matched a restarted mapping
  /// service yet, or been dropped while ownership passed to a standby, and
  /// no later patch would show the gap.
  void expect(int step);
  const MapReplica& replica() const { return replica_; }
  /// How many mapping services it follows (writers of map/updates matched).
  int matched_writers() const { return patches_->matched_writers(); }
  /// Adds its readers to `waiter`.
  void watch_with(Waiter& waiter) {
    waiter.add(*patches_);
    waiter.add(*snapshots_);
  }

 private:
  std::string name_;
  std::uint32_t episode_;
  MapReplica replica_;
  std::unique_ptr<Reader<msg::MapPatchPubSubType>> patches_;
  std::unique_ptr<Reader<msg::MapSnapshotPubSubType>> snapshots_;
  std::unique_ptr<Writer<msg::MapResyncRequestPubSubType>> resync_;
  std::int64_t last_request_ms_{0};
  int expected_step_{-1};
  std::int64_t expected_since_ms_{0};
};

}  // namespace comap::dds
