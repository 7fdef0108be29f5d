#pragma once
// Topic names (DESIGN.md section 4). Types live in idl/comap/msg/.

namespace comap::dds::topics {

inline constexpr const char* kRobots = "fleet/robots";
inline constexpr const char* kSpawn = "fleet/spawn";
inline constexpr const char* kRemove = "fleet/remove";
inline constexpr const char* kFleetReply = "fleet/reply";
inline constexpr const char* kDepth = "sensor/depth";
inline constexpr const char* kPose = "state/pose";
inline constexpr const char* kMapUpdates = "map/updates";
inline constexpr const char* kMapSnapshot = "map/snapshot";
inline constexpr const char* kGoals = "plan/goals";
inline constexpr const char* kActions = "control/actions";
inline constexpr const char* kPlannerStatus = "plan/status";
inline constexpr const char* kClock = "sim/clock";
inline constexpr const char* kEpisode = "sim/episode";
inline constexpr const char* kPolicy = "train/policy";
inline constexpr const char* kExperience = "train/experience";
inline constexpr const char* kHealth = "services/health";

}  // namespace comap::dds::topics
