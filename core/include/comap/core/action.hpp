#pragma once
// The robots' discrete actions (paper section 5.1).

#include <optional>
#include <string>

namespace comap {

enum class Action { kStop = 0, kMoveForward = 1, kTurnLeft = 2, kTurnRight = 3 };

inline const char* to_string(Action a) {
  switch (a) {
    case Action::kStop: return "stop";
    case Action::kMoveForward: return "move_forward";
    case Action::kTurnLeft: return "turn_left";
    case Action::kTurnRight: return "turn_right";
  }
  return "invalid";
}

inline std::optional<Action> action_from_string(const std::string& s) {
  for (Action a : {Action::kStop, Action::kMoveForward, Action::kTurnLeft, Action::kTurnRight})
    if (s == to_string(a)) return a;
  return std::nullopt;
}

}  // namespace comap
