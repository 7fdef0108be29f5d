#include "comap/core/depth_mm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "comap/core/rng.hpp"

namespace comap {
namespace {

// What depth_to_mm computed before it avoided libm: the simulated images and
// every recorded result depend on these exact values.
std::uint16_t reference_mm(float metres) {
  if (std::isnan(metres)) return 0;
  return static_cast<std::uint16_t>(std::clamp(std::lround(metres * 1000.0f), 0L, 65535L));
}

TEST(DepthToMm, EqualsLroundAtEveryHalfMillimetreBoundary) {
  // The floats nearest each k + 0.5 mm, where rounding could go either way.
  for (int k = 0; k <= 65536; ++k) {
    float m = static_cast<float>((k + 0.5) / 1000.0);
    for (int i = 0; i < 4; ++i) m = std::nextafter(m, 0.0f);
    for (int i = 0; i < 9; ++i, m = std::nextafter(m, 100.0f))
      ASSERT_EQ(depth_to_mm(m), reference_mm(m)) << "at " << m << " m";
  }
}

TEST(DepthToMm, EqualsLroundOnRandomDepths) {
  Rng rng(3);
  for (int i = 0; i < 1'000'000; ++i) {
    const float m = static_cast<float>(rng.uniform(-1.0, 70.0));
    ASSERT_EQ(depth_to_mm(m), reference_mm(m)) << "at " << m << " m";
  }
}

TEST(DepthToMm, ClampsAndTakesNoReturnsAsZero) {
  EXPECT_EQ(depth_to_mm(0.0f), 0);
  EXPECT_EQ(depth_to_mm(-3.0f), 0);
  EXPECT_EQ(depth_to_mm(std::numeric_limits<float>::quiet_NaN()), 0);
  EXPECT_EQ(depth_to_mm(-std::numeric_limits<float>::infinity()), 0);
  EXPECT_EQ(depth_to_mm(std::numeric_limits<float>::infinity()), 65535);
  EXPECT_EQ(depth_to_mm(80.0f), 65535);
  EXPECT_EQ(depth_to_mm(1.2345f), 1235);  // half a millimetre away from zero, as lround
  EXPECT_FLOAT_EQ(round_depth_to_mm(2.0004f), 2.0f);
}

}  // namespace
}  // namespace comap
