#include "comap/core/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "comap/core/result.hpp"

namespace comap {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

/// The message parse_config throws for `yaml`, or "" when it does not throw.
std::string error_of(const std::string& yaml) {
  try {
    parse_config(yaml, "config 'test.yaml'");
  } catch (const Exception& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsAreThePapersValues) {
  const Config c;
  EXPECT_EQ(c.map.size_cells, 0);  // fit the scene: the paper's 480 x 480 for every scene that fits in it
  EXPECT_FALSE(c.map.crop);
  EXPECT_DOUBLE_EQ(c.map.resolution_m, 0.1);
  EXPECT_DOUBLE_EQ(c.robot.forward_step_m, 0.065);
  EXPECT_DOUBLE_EQ(c.robot.turn_step_deg, 12.5);
  EXPECT_EQ(c.camera.width, 96);
  EXPECT_DOUBLE_EQ(c.camera.hfov_deg, 90.0);
  EXPECT_DOUBLE_EQ(c.mapping.range_m, 3.2);
  EXPECT_EQ(c.planning.global_period_steps, 25);
  EXPECT_DOUBLE_EQ(c.planning.controller_threshold_deg, 12.5);
  EXPECT_DOUBLE_EQ(c.planning.fmm_epsilon, 0.001);
  EXPECT_DOUBLE_EQ(c.planning.fmm_tau, 4.0);
  EXPECT_DOUBLE_EQ(c.planning.fmm_lambda_o, 0.25);
  EXPECT_DOUBLE_EQ(c.episode.spawn_radius_m, 3.0);
  EXPECT_EQ(c.episode.max_steps, 5000);
  EXPECT_EQ(c.episode.max_steps_large, 10000);
  EXPECT_DOUBLE_EQ(c.episode.step_reward, -0.015);
  EXPECT_DOUBLE_EQ(c.episode.area_reward_per_m2, 0.005);
}

TEST(Config, FileOverridesOnlyTheKeysItNames) {
  const Config c = parse_config("seed: 17\nmapping:\n  range_m: 4.5\nrobot:\n  actuation_noise: false\n");
  EXPECT_EQ(c.seed, 17u);
  EXPECT_DOUBLE_EQ(c.mapping.range_m, 4.5);
  EXPECT_FALSE(c.robot.actuation_noise);
  EXPECT_DOUBLE_EQ(c.mapping.floor_offset_m, 0.05);  // untouched default
}

TEST(Config, EmptyFileAndEmptySectionKeepDefaults) {
  EXPECT_DOUBLE_EQ(parse_config("").map.resolution_m, 0.1);
  EXPECT_DOUBLE_EQ(parse_config("map:\n").map.resolution_m, 0.1);
}

TEST(Config, YamlRoundTrips) {
  Config c;
  c.seed = 99;
  c.mapping.range_m = 2.75;
  c.robot.actuation_noise = false;
  c.log.level = "debug";
  const Config back = parse_config(to_yaml(c));
  EXPECT_EQ(to_yaml(back), to_yaml(c));
  EXPECT_EQ(back.seed, 99u);
  EXPECT_DOUBLE_EQ(back.mapping.range_m, 2.75);
  EXPECT_FALSE(back.robot.actuation_noise);
  EXPECT_EQ(back.log.level, "debug");
}

TEST(Config, ShippedDefaultFileMatchesTheCompiledDefaults) {
  const Config shipped = load_config(std::string(COMAP_SOURCE_DIR) + "/config/default.yaml");
  EXPECT_EQ(to_yaml(shipped), to_yaml(Config{}));
}

TEST(ConfigErrors, UnknownKeyNamesFileLineKeyAndTheKnownKeys) {
  const std::string e = error_of("mapping:\n  range_m: 3.0\n  rnage_m: 4\n");
  EXPECT_THAT(e, AllOf(HasSubstr("config 'test.yaml' line 3"), HasSubstr("unknown key 'mapping.rnage_m'"),
                       HasSubstr("range_m"), HasSubstr("floor_offset_m")));
  EXPECT_THAT(error_of("colour: blue\n"), HasSubstr("unknown key 'colour'"));
}

TEST(ConfigErrors, WrongTypeNamesKeyValueAndExpectedType) {
  EXPECT_THAT(error_of("map:\n  size_cells: big\n"),
              AllOf(HasSubstr("line 2"), HasSubstr("key 'map.size_cells' = 'big'"), HasSubstr("expected an integer")));
  EXPECT_THAT(error_of("map:\n  size_cells: 3.5\n"), HasSubstr("expected an integer"));
  for (const char* n : {"8", "-1", "2049"})
    EXPECT_THAT(error_of(std::string("map:\n  size_cells: ") + n + "\n"),
                AllOf(HasSubstr("key 'map.size_cells' = '" + std::string(n) + "'"),
                      HasSubstr("expected an integer that is 0 (fit the scene) or in [16, 2048]")));
  EXPECT_THAT(error_of("robot:\n  actuation_noise: maybe\n"), HasSubstr("expected true or false"));
  EXPECT_THAT(error_of("mapping:\n  range_m: [1, 2]\n"), HasSubstr("key 'mapping.range_m' = a list"));
  EXPECT_THAT(error_of("seed: -3\n"), HasSubstr("expected a non-negative integer"));
  EXPECT_THAT(error_of("robot: 5\n"), HasSubstr("key 'robot' = '5': expected a mapping"));
  EXPECT_THAT(error_of("[1, 2]\n"), HasSubstr("expected a mapping of keys at the top"));
}

TEST(ConfigErrors, OutOfRangeNamesTheRange) {
  EXPECT_THAT(error_of("map:\n  resolution_m: -0.05\n"),
              AllOf(HasSubstr("key 'map.resolution_m' = '-0.05'"), HasSubstr("expected a finite number in [0.01, 1]")));
  EXPECT_THAT(error_of("planning:\n  global_period_steps: 0\n"), HasSubstr("in [1, 10000]"));
  EXPECT_THAT(error_of("log:\n  level: loud\n"), HasSubstr("one of: trace, debug, info, warn, error, off"));
}

TEST(ConfigErrors, NaNAndInfinityAreRefused) {
  EXPECT_THAT(error_of("mapping:\n  range_m: .nan\n"), HasSubstr("expected a finite number"));
  EXPECT_THAT(error_of("episode:\n  step_reward: .inf\n"), HasSubstr("expected a finite number"));
}

TEST(ConfigErrors, BrokenYamlNamesTheLine) {
  EXPECT_THAT(error_of("map:\n  size_cells: [1,\n"), AllOf(HasSubstr("config 'test.yaml'"), HasSubstr("invalid YAML")));
}

TEST(ConfigErrors, MessagesAreOneLine) {
  for (const char* yaml : {"x: 1\n", "map:\n  size_cells: q\n", "map:\n  resolution_m: 9\n", "a: [\n"})
    EXPECT_THAT(error_of(yaml), AllOf(Not(HasSubstr("\n")), Not(testing::IsEmpty())));
}

TEST(ConfigErrors, MissingFileIsNamed) {
  try {
    load_config("/nonexistent/comap.yaml");
    FAIL();
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kIoError);
    EXPECT_THAT(e.what(), HasSubstr("'/nonexistent/comap.yaml'"));
  }
}

TEST(ConfigErrors, ADirectoryIsRefusedNotReadAsAnEmptyFile) {
  const std::string dir = (std::filesystem::temp_directory_path() / "comap_config_dir_test").string();
  std::filesystem::create_directories(dir);
  try {
    load_config(dir);
    FAIL() << "a directory was read as a config";
  } catch (const Exception& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("config '" + dir + "'"), HasSubstr("not a regular file (a directory)")));
  }
  std::filesystem::remove_all(dir);
}

TEST(Seeds, DecimalWholeNumbersUpTo64BitsAreSeeds) {
  EXPECT_EQ(parse_seed("0", "--seed"), 0u);
  EXPECT_EQ(parse_seed("42", "--seed"), 42u);
  EXPECT_EQ(parse_seed("18446744073709551615", "--seed"), 18446744073709551615ull);
  EXPECT_EQ(seed_problem("7"), "");
}

TEST(Seeds, SignsOverflowAndOtherTextAreRefusedNamingInputAndValue) {
  auto error_of_seed = [](const std::string& text) {
    try {
      parse_seed(text, "--seed");
    } catch (const Exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // strtoull, which CLI11 uses, wraps "-5" to 18446744073709551611.
  EXPECT_EQ(error_of_seed("-5"), "--seed: expected a seed: a whole number in [0, 18446744073709551615], got '-5'");
  EXPECT_THAT(error_of_seed("18446744073709551616"),
              AllOf(HasSubstr("--seed: "), HasSubstr("got '18446744073709551616' (more than 64 bits)")));
  for (const char* bad : {"", "+5", " 5", "5 ", "0x10", "1.5", "1e3", "five"})
    EXPECT_THAT(error_of_seed(bad), HasSubstr("got '" + std::string(bad) + "'")) << bad;
}

TEST(Seeds, OverridesRefuseNegativeAndOversizedSeeds) {
  Config c;
  for (const char* bad : {"seed=-5", "seed=99999999999999999999"}) {
    try {
      apply_override(c, bad);
      ADD_FAILURE() << bad << " was taken";
    } catch (const Exception& e) {
      EXPECT_THAT(e.what(), AllOf(HasSubstr("override '" + std::string(bad) + "'"), HasSubstr("key 'seed'"),
                                  HasSubstr("expected a non-negative integer")));
    }
  }
  EXPECT_EQ(c.seed, 1u);
}

TEST(ConfigErrors, FailedLoadLeavesTheConfigUntouched) {
  Config c;
  c.mapping.range_m = 2.0;
  EXPECT_THROW(merge_config(c, "mapping:\n  range_m: 5.0\n  bogus: 1\n", "t"), Exception);
  // range_m was read before the unknown key was found; a half-applied file must not stick.
  EXPECT_DOUBLE_EQ(c.mapping.range_m, 2.0);
}

TEST(ConfigOverride, SetsNestedKeysWithTheSameChecks) {
  Config c;
  apply_override(c, "planning.global_period_steps=10");
  apply_override(c, "seed=5");
  EXPECT_EQ(c.planning.global_period_steps, 10);
  EXPECT_EQ(c.seed, 5u);
  try {
    apply_override(c, "planning.global_period_steps=-1");
    FAIL();
  } catch (const Exception& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("override 'planning.global_period_steps=-1'"), HasSubstr("in [1, 10000]")));
  }
  EXPECT_EQ(c.planning.global_period_steps, 10);
  EXPECT_THROW(apply_override(c, "planning.nope=1"), Exception);
  EXPECT_THROW(apply_override(c, "no_equals_sign"), Exception);
  EXPECT_THROW(apply_override(c, "a..b=1"), Exception);
}

}  // namespace
}  // namespace comap
