#pragma once
// SE(2) poses in the world frame: x, y in metres, theta in radians,
// counter-clockwise from the world x axis, always kept in [-pi, pi).

#include <cmath>
#include <numbers>

namespace comap {

/// Wraps an angle in radians into [-pi, pi).
inline double wrap_angle(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  if (a < 0.0) a += kTwoPi;
  return a - std::numbers::pi;
}

inline constexpr double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
inline constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }

struct Point2 {
  double x{0.0};
  double y{0.0};

  friend Point2 operator+(Point2 a, Point2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Point2 operator*(double s, Point2 p) { return {s * p.x, s * p.y}; }
  friend bool operator==(Point2, Point2) = default;
  double norm() const { return std::hypot(x, y); }
};

/// A rigid transform of the plane. `a * b` composes (apply b, then a), so
/// world_T_camera = world_T_robot * robot_T_camera.
struct Pose2 {
  double x{0.0};
  double y{0.0};
  double theta{0.0};

  Pose2() = default;
  Pose2(double x_, double y_, double theta_) : x(x_), y(y_), theta(wrap_angle(theta_)) {}

  Point2 translation() const { return {x, y}; }

  /// Maps a point from this pose's frame into the parent frame.
  Point2 transform(Point2 p) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * p.x - s * p.y, y + s * p.x + c * p.y};
  }

  Pose2 inverse() const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {-(c * x + s * y), s * x - c * y, -theta};
  }

  friend Pose2 operator*(const Pose2& a, const Pose2& b) {
    const Point2 t = a.transform(b.translation());
    return {t.x, t.y, a.theta + b.theta};
  }

  bool is_finite() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(theta); }
  friend bool operator==(const Pose2&, const Pose2&) = default;
};

/// Smallest signed difference a - b of two angles, in [-pi, pi).
inline double angle_diff(double a, double b) { return wrap_angle(a - b); }

}  // namespace comap
