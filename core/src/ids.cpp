#include "comap/core/ids.hpp"

#include <algorithm>

namespace comap {

namespace {
bool allowed(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '.';
}

/// The id as it may be shown in an error: cut short, unprintable bytes as '?'.
std::string shown(std::string_view text) {
  std::string s(text.substr(0, 24));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return text.size() > 24 ? s + "..." : s;
}
}  // namespace

Result<RobotId> make_robot_id(std::string_view text, std::string_view what) {
  const std::string where(what);
  if (text.empty()) return make_error(ErrorCode::kInvalidArgument, where + ": empty robot id");
  if (text.size() > kMaxRobotIdLength)
    return make_error(ErrorCode::kInvalidArgument, where + ": robot id '" + shown(text) + "' has " +
                                                       std::to_string(text.size()) + " characters, at most " +
                                                       std::to_string(kMaxRobotIdLength) + " are allowed");
  if (auto bad = std::find_if_not(text.begin(), text.end(), allowed); bad != text.end())
    return make_error(ErrorCode::kInvalidArgument,
                      where + ": robot id '" + shown(text) + "' has a character other than a letter, a digit, "
                              "'_', '-' or '.' at position " + std::to_string(bad - text.begin()));
  return RobotId(std::string(text));
}

}  // namespace comap
