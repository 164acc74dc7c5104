// Planar geometry used by every behaviour: vectors, poses, frames, rectangles, field sides.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace roleswap::behaviours {

/// A planar vector: a point or a desired velocity, in the world frame or in a robot's frame.
using Vec2 = Eigen::Vector2d;

inline constexpr double kPi = 3.14159265358979323846;

/// A robot's pose in the world frame: position in metres, heading in radians (0 = towards +x,
/// the opponents' goal; counter-clockwise positive).
struct Pose {
  Vec2 position = Vec2::Zero();
  double heading = 0.0;
};

/// Wraps an angle into (-pi, pi].
inline double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

/// A vector rotated by `angle` radians counter-clockwise.
inline Vec2 rotated(const Vec2& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

/// v turned a quarter turn counter-clockwise (to the robot's left when v points ahead).
inline Vec2 left_perpendicular(const Vec2& v) { return {-v.y(), v.x()}; }

/// z component of the cross product: > 0 when b lies counter-clockwise of a.
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// A world point seen from a robot: egocentric, x ahead, y to the left.
inline Vec2 to_ego(const Pose& robot, const Vec2& world) {
  return rotated(world - robot.position, -robot.heading);
}
/// An egocentric point placed back in the world frame.
inline Vec2 to_world(const Pose& robot, const Vec2& ego) {
  return robot.position + rotated(ego, robot.heading);
}
/// An egocentric direction (no translation) placed in the world frame, and back.
inline Vec2 direction_to_world(const Pose& robot, const Vec2& ego) { return rotated(ego, robot.heading); }
inline Vec2 direction_to_ego(const Pose& robot, const Vec2& world) { return rotated(world, -robot.heading); }

/// The egocentric point at `range` metres, `bearing` radians (counter-clockwise from ahead).
inline Vec2 from_polar(double range, double bearing) {
  return {range * std::cos(bearing), range * std::sin(bearing)};
}

inline bool finite(const Vec2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

/// An axis-aligned rectangle of the field (danger zones, penalty box), bounds inclusive.
struct Rect {
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  bool contains(const Vec2& p) const {
    return p.x() >= min_x && p.x() <= max_x && p.y() >= min_y && p.y() <= max_y;
  }
  Vec2 centre() const { return {(min_x + max_x) / 2, (min_y + max_y) / 2}; }
  /// The nearest point of the rectangle to p.
  Vec2 clamp(const Vec2& p) const {
    return {std::fmin(std::fmax(p.x(), min_x), max_x), std::fmin(std::fmax(p.y(), min_y), max_y)};
  }
};

/// A side of the field as seen by our team attacking towards +x: left is +y, right is -y.
enum class Side : std::uint8_t { left = 0, right = 1, centre = 2 };

inline constexpr std::string_view to_string(Side s) {
  switch (s) {
    case Side::left: return "left";
    case Side::right: return "right";
    case Side::centre: return "centre";
  }
  return "?";
}
/// The other side; centre stays centre.
inline constexpr Side opposite(Side s) {
  return s == Side::left ? Side::right : s == Side::right ? Side::left : Side::centre;
}
/// +1 for left, -1 for right, 0 for centre: the sign of y on that side.
inline constexpr double side_sign(Side s) { return s == Side::left ? 1.0 : s == Side::right ? -1.0 : 0.0; }

}  // namespace roleswap::behaviours
