#include "roleswap/behaviours/drive.hpp"

#include <algorithm>
#include <cmath>

namespace roleswap::behaviours {

DriveCommand wheel_command(double speed, double turn_rate, const DriveParams& p) {
  double left = speed - turn_rate * p.wheel_base / 2;
  double right = speed + turn_rate * p.wheel_base / 2;
  const double peak = std::max(std::fabs(left), std::fabs(right));
  if (peak > p.top_speed && peak > 0.0) {
    const double k = p.top_speed / peak;  // same factor for both keeps the curvature
    speed *= k;
    turn_rate *= k;
    left *= k;
    right *= k;
  }
  return {speed, turn_rate, left, right};
}

DriveCommand follow_vector(const Vec2& desired, double speed_limit, const DriveParams& p) {
  const double magnitude = std::min(desired.norm(), 1.0);
  if (!(magnitude > 1e-6)) return wheel_command(0.0, 0.0, p);
  const double error = std::atan2(desired.y(), desired.x());
  const double limit = std::clamp(speed_limit, 0.0, p.top_speed);
  const double turn = std::clamp(p.turn_gain * error, -p.max_turn_rate, p.max_turn_rate);
  const double speed = std::fabs(error) > p.turn_in_place_angle ? 0.0 : limit * magnitude * std::cos(error);
  return wheel_command(std::max(speed, 0.0), turn, p);
}

DriveCommand turn_towards(double bearing, const DriveParams& p) {
  const double turn = std::clamp(p.turn_gain * wrap_angle(bearing), -p.max_turn_rate, p.max_turn_rate);
  return wheel_command(0.0, turn, p);
}

DriveCommand search_rotation(int direction, const DriveParams& p) {
  return wheel_command(0.0, direction < 0 ? -p.search_turn_rate : p.search_turn_rate, p);
}

}  // namespace roleswap::behaviours
