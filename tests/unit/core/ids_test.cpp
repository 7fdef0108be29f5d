// The one robot id rule (core/ids.hpp), used by the command line, comap-robot,
// the simulator's spawn path and every DDS message.
#include <gtest/gtest.h>

#include <vector>

#include "comap/core/ids.hpp"

namespace comap {
namespace {

TEST(RobotIdRule, TakesLettersDigitsAndSeparatorsUpToSixtyFourCharacters) {
  for (const std::string& ok : std::vector<std::string>{"robot_0", "scout", "r-17.b", std::string(64, 'a')}) {
    auto id = make_robot_id(ok, "--id");
    ASSERT_TRUE(id.ok()) << ok << ": " << id.error().message;
    EXPECT_EQ(id->str(), ok);
  }
}

TEST(RobotIdRule, RefusesEmptyTooLongAndOddIdsNamingWhereAndWhy) {
  auto empty = make_robot_id("", "fleet/spawn 'q1'");
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().message, "fleet/spawn 'q1': empty robot id");

  auto too_long = make_robot_id(std::string(300, 'x'), "--id");
  ASSERT_FALSE(too_long.ok());
  EXPECT_NE(too_long.error().message.find("--id: robot id 'xxxxxxxxxxxxxxxxxxxxxxxx...' has 300 characters, at most 64"),
            std::string::npos)
      << too_long.error().message;
  EXPECT_TRUE(make_robot_id(std::string(65, 'x'), "--id").error().message.find("65 characters") != std::string::npos);

  for (const std::string& bad : std::vector<std::string>{"robot 0", "r/1", "\xff\xfe", "a\nb", "ünï"}) {
    auto id = make_robot_id(bad, "--id");
    ASSERT_FALSE(id.ok()) << bad;
    EXPECT_NE(id.error().message.find("a character other than a letter, a digit"), std::string::npos) << bad;
    // Unprintable bytes never reach the message (it goes to logs and terminals).
    for (char c : id.error().message) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << id.error().message;
  }
}

}  // namespace
}  // namespace comap
