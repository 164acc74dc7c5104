// From a desired egocentric vector to commands a differential drive (the Cye) can follow.
#pragma once

#include "roleswap/behaviours/geometry.hpp"
#include "roleswap/behaviours/params.hpp"

namespace roleswap::behaviours {

/// Forward speed (m/s) and turn rate (rad/s, counter-clockwise positive), and the same as wheel
/// speeds (m/s): speed = (left + right) / 2, turn_rate = (right - left) / wheel_base.
struct DriveCommand {
  double speed = 0.0;
  double turn_rate = 0.0;
  double left = 0.0;
  double right = 0.0;
};

/// Wheel speeds for (speed, turn_rate), both scaled down together (keeping the curvature) when a
/// wheel would exceed the top speed.
DriveCommand wheel_command(double speed, double turn_rate, const DriveParams& p);

/// Follows `desired` (egocentric; magnitude 0..1 is the fraction of `speed_limit`): turns towards
/// it at turn_gain * heading error (clamped), drives at speed_limit * |desired| * cos(error), and
/// turns in place when the error exceeds turn_in_place_angle. Never drives backwards, never exceeds
/// speed_limit (itself clamped to the top speed) nor the top speed on either wheel.
DriveCommand follow_vector(const Vec2& desired, double speed_limit, const DriveParams& p);

/// Rotates in place towards an egocentric bearing (rad), e.g. to track the ball.
DriveCommand turn_towards(double bearing, const DriveParams& p);

/// Rotates in place at the search rate (+1 counter-clockwise, -1 clockwise).
DriveCommand search_rotation(int direction, const DriveParams& p);

}  // namespace roleswap::behaviours
