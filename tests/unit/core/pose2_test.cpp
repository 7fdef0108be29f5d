#include "comap/core/pose2.hpp"

#include <gtest/gtest.h>

#include "comap/core/rng.hpp"

namespace comap {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WrapAngle, StaysInHalfOpenRange) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), -kPi);  // [-pi, pi): pi maps to -pi
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), -kPi);
  EXPECT_NEAR(wrap_angle(3 * kPi / 2), -kPi / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(-3 * kPi / 2), kPi / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(10 * kPi + 0.25), 0.25, 1e-9);
  EXPECT_NEAR(wrap_angle(-10 * kPi - 0.25), -0.25, 1e-9);
  Rng rng(7);
  for (int i = 0; i < 10000; ++i) {
    const double a = rng.uniform(-1000.0, 1000.0);
    const double w = wrap_angle(a);
    EXPECT_GE(w, -kPi);
    EXPECT_LT(w, kPi);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-9);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-9);
  }
}

TEST(AngleDiff, TakesTheShortWayRound) {
  EXPECT_NEAR(angle_diff(deg_to_rad(170), deg_to_rad(-170)), deg_to_rad(-20), 1e-12);
  EXPECT_NEAR(angle_diff(deg_to_rad(-170), deg_to_rad(170)), deg_to_rad(20), 1e-12);
}

TEST(Pose2, ConstructorWrapsTheAngle) { EXPECT_NEAR(Pose2(0, 0, 2 * kPi + 0.1).theta, 0.1, 1e-12); }

TEST(Pose2, TransformsPointsIntoTheParentFrame) {
  const Pose2 robot(1.0, 2.0, kPi / 2);
  const Point2 p = robot.transform({1.0, 0.0});  // one metre ahead of a robot facing +y
  EXPECT_NEAR(p.x, 1.0, 1e-12);
  EXPECT_NEAR(p.y, 3.0, 1e-12);
}

TEST(Pose2, ComposeThenInverseIsIdentity) {
  Rng rng(42);
  for (int i = 0; i < 1000; ++i) {
    const Pose2 a(rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-4, 4));
    const Pose2 b(rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-4, 4));
    const Pose2 round = (a * b) * b.inverse();
    EXPECT_NEAR(round.x, a.x, 1e-9);
    EXPECT_NEAR(round.y, a.y, 1e-9);
    EXPECT_NEAR(angle_diff(round.theta, a.theta), 0.0, 1e-9);
    const Pose2 id = a.inverse() * a;
    EXPECT_NEAR(id.x, 0.0, 1e-9);
    EXPECT_NEAR(id.y, 0.0, 1e-9);
    EXPECT_NEAR(id.theta, 0.0, 1e-9);
    // Composition agrees with transforming points one frame at a time.
    const Point2 p{rng.uniform(-5, 5), rng.uniform(-5, 5)};
    const Point2 q1 = (a * b).transform(p), q2 = a.transform(b.transform(p));
    EXPECT_NEAR(q1.x, q2.x, 1e-9);
    EXPECT_NEAR(q1.y, q2.y, 1e-9);
  }
}

TEST(Pose2, DetectsNonFiniteValues) {
  EXPECT_TRUE(Pose2(1, 2, 3).is_finite());
  Pose2 p;
  p.x = std::nan("");
  EXPECT_FALSE(p.is_finite());
}

}  // namespace
}  // namespace comap
