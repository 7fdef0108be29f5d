#pragma once
// The mapping service's state on disk, so that a mapping service restarted
// mid-run (with no hot standby) picks up where the dead one left off: the
// map without robots, where the robots stood, and the step and version the
// map was at. Together with the frames of the later steps (the simulator
// keeps them, transient local) it rebuilds exactly the map that was lost.
//
// The file: one text line
//   comap-mapping-state 1 EPISODE STEP VERSION WIDTH HEIGHT RESOLUTION ORIGIN_X ORIGIN_Y ROBOTS BYTES
// then per robot a line "ID_LENGTH ID X Y THETA", then BYTES bytes of the
// map in the wire encoding (map_codec.hpp, rle2). Written to a temporary file
// and renamed over the old one, so a crash mid-write leaves the last good one.

#include <cstdint>
#include <map>
#include <string>

#include "comap/core/ids.hpp"
#include "comap/core/occupancy_map.hpp"
#include "comap/core/pose2.hpp"
#include "comap/core/result.hpp"

namespace comap::mapping {

struct MapperState {
  std::uint32_t episode{0};
  int step{-1};               ///< the last step integrated
  std::uint32_t version{0};   ///< the map version published for it
  OccupancyMap static_map;    ///< Mapper::static_map()
  std::map<RobotId, Pose2> robots;
};

Result<void> save_state(const std::string& path, const MapperState& state);
/// Reads a state file; anything malformed is an error naming the file and what.
Result<MapperState> load_state(const std::string& path);

}  // namespace comap::mapping
