#pragma once
// The fleet as fleet/robots tells it (DESIGN.md section 4): a robot is in the
// fleet while its RobotInfo instance is alive. Its writer disposing the
// instance means it left; the writer's liveliness lapsing (the process that
// announced it died: kill -9, a crash, a pulled cable) means it was lost.
//
// How the end shows in Fast DDS 2.9: a disposal arrives as a sample without
// data, told apart by the instance handle the roster remembered from the
// robot's first sample (there is no DataReader::get_key_value). A writer's
// lost liveliness, or its unmatching when its participant's lease ends,
// arrives as no sample at all, only as a listener status naming the writer:
// the roster keeps which writer announced each robot.

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/ids.hpp"
#include "comap/dds/inbound.hpp"
#include "comap/dds/participant.hpp"
#include "comap/msg/fleetPubSubTypes.h"

namespace comap::dds {

class FleetRoster final {
 public:
  struct Event {
    enum class Kind {
      kJoined,  ///< a new instance, alive
      kLeft,    ///< disposed by its writer
      kLost,    ///< no writer alive any more (liveliness lost)
      kClaimed, ///< another writer announced an id already in the fleet: refused, the robot stays its first writer's
    };
    Kind kind;
    RobotId id;
    msg::RobotInfo info;  ///< as last announced
  };

  explicit FleetRoster(Participant& participant);
  ~FleetRoster();

  /// Takes what came on fleet/robots, and the ends of the writers that
  /// announced robots. Malformed announcements (a bad id, a NaN body), a
  /// second writer's claim on a robot's id and a disposal by a writer that
  /// did not announce the robot are counted in `rejected`, if given.
  /// A robot belongs to the writer that announced it first: only that
  /// writer's disposal or end removes it.
  std::vector<Event> poll(Rejections* rejected = nullptr);
  /// The robots alive now, by id.
  const std::map<RobotId, msg::RobotInfo>& alive() const { return alive_; }

 private:
  using Handle = std::array<std::uint8_t, 16>;
  class WriterWatch;  // the listener: writers that lost liveliness or left, on Fast DDS's threads
  std::unique_ptr<WriterWatch> watch_;  // outlives reader_
  std::unique_ptr<Reader<msg::RobotInfoPubSubType>> reader_;
  std::map<Handle, RobotId> id_of_;      // instance -> robot
  std::map<RobotId, Handle> writer_of_;  // robot -> the writer that announced it
  std::map<RobotId, msg::RobotInfo> alive_;
};

/// The request id of the simulator's answer on fleet/reply to a robot that
/// announced itself on fleet/robots (taken, or refused and why).
inline std::string roster_request_id(const RobotId& id) { return "fleet/robots:" + id.str(); }

}  // namespace comap::dds
