#include "comap/core/result.hpp"

#include <gtest/gtest.h>

namespace comap {
namespace {

Result<int> parse_positive(int v) {
  if (v <= 0) return make_error(ErrorCode::kInvalidArgument, "expected > 0, got " + std::to_string(v));
  return v;
}

TEST(Result, HoldsAValueOrAnError) {
  const auto ok = parse_positive(4);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, 4);
  EXPECT_THROW((void)ok.error(), std::logic_error);

  const auto bad = parse_positive(-1);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad.error().message, "expected > 0, got -1");
  EXPECT_EQ(bad.value_or(7), 7);
}

TEST(Result, ValueOnAnErrorThrowsItsMessage) {
  const auto bad = parse_positive(0);
  try {
    (void)bad.value();
    FAIL() << "value() on an error must throw";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_STREQ(e.what(), "expected > 0, got 0");
  }
}

TEST(Result, VoidResult) {
  Result<void> ok;
  EXPECT_TRUE(ok.ok());
  EXPECT_NO_THROW(ok.value());
  Result<void> bad = make_error(ErrorCode::kNotFound, "robot 'r9'");
  EXPECT_FALSE(bad.ok());
  EXPECT_THROW(bad.value(), Exception);
  EXPECT_EQ(bad.error().what(), "not found: robot 'r9'");
}

}  // namespace
}  // namespace comap
