#pragma once
// Strong identifier types, so a robot id is never confused with another string.

#include <functional>
#include <ostream>
#include <string>
#include <utility>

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

}  // namespace comap

template <>
struct std::hash<comap::RobotId> {
  std::size_t operator()(const comap::RobotId& id) const noexcept { return std::hash<std::string>{}(id.str()); }
};
