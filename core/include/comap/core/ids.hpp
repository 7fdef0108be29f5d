#pragma once
// Strong identifier types, so a robot id is never confused with another string.

#include <cstddef>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>

#include "comap/core/result.hpp"

namespace comap {

class RobotId {
 public:
  RobotId() = default;
  explicit RobotId(std::string value) : value_(std::move(value)) {}

  const std::string& str() const { return value_; }
  bool empty() const { return value_.empty(); }

  friend auto operator<=>(const RobotId&, const RobotId&) = default;
  friend std::ostream& operator<<(std::ostream& os, const RobotId& id) { return os << id.value_; }

 private:
  std::string value_;
};

/// The longest robot id: the same everywhere an id enters (the command line,
/// comap-robot, the simulator's spawn path, every DDS message), and well
/// inside what a DDS key may hold (fastddsgen sizes a key string for 255).
inline constexpr std::size_t kMaxRobotIdLength = 64;

/// The one rule for a robot id: 1 to kMaxRobotIdLength characters, each a
/// letter, a digit, '_', '-' or '.', so that an id is safe in a log line, a
/// file name and a DDS key. `what` names where it came from in the error,
/// e.g. "fleet/spawn 'r-17'" or "--id".
Result<RobotId> make_robot_id(std::string_view text, std::string_view what);

}  // namespace comap

template <>
struct std::hash<comap::RobotId> {
  std::size_t operator()(const comap::RobotId& id) const noexcept { return std::hash<std::string>{}(id.str()); }
};
