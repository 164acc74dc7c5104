#include "roleswap/sim/teams.hpp"

#include <algorithm>
#include <cmath>

namespace roleswap::sim {

namespace {
constexpr TimeUs kBallMemory = 1'500'000;   // forget a ball unseen for 1.5 s
constexpr TimeUs kSearchBeforeHome = 4'000'000;  // search in place this long, then go home
constexpr int kPositionEvery = 10;          // ticks between "position" broadcasts (2 Hz at 20 Hz)

WheelCommand limit(double v, double w, const RobotParams& robot) {
  double l = v - w * robot.wheel_track / 2, r = v + w * robot.wheel_track / 2;
  const double m = std::max(std::abs(l), std::abs(r));
  if (m > robot.max_wheel_speed) {
    l *= robot.max_wheel_speed / m;
    r *= robot.max_wheel_speed / m;
  }
  return {l, r};
}

Message position_message(const Perception& p) {
  Message m;
  m.topic = "position";
  // x, y in cm and heading in centiradians, little-endian int16 (the payload is for show here).
  const auto put = [&m](double v) {
    const auto q = static_cast<std::int16_t>(std::clamp(std::lround(v), -32767L, 32767L));
    m.payload.push_back(static_cast<std::uint8_t>(q & 0xFF));
    m.payload.push_back(static_cast<std::uint8_t>((q >> 8) & 0xFF));
  };
  put(p.odometry.x * 100);
  put(p.odometry.y * 100);
  put(p.odometry.theta * 100);
  return m;
}

}  // namespace

WheelCommand steer_to(const Pose2& pose, double tx, double ty, double speed, const RobotParams& robot) {
  const double dx = tx - pose.x, dy = ty - pose.y;
  const double dist = std::hypot(dx, dy);
  if (dist < 1e-6) return {};
  const double e = wrap_angle(std::atan2(dy, dx) - pose.theta);
  if (std::abs(e) > 0.8) return rotate(std::copysign(std::min(2.5, 3.0 * std::abs(e)), e), robot);
  const double v = std::min(speed * std::cos(e), 1.5 * dist + 0.1);
  return limit(v, 3.0 * e, robot);
}

WheelCommand rotate(double rate, const RobotParams& robot) { return limit(0, rate, robot); }

void BallTracker::update(const Perception& p) {
  if (!p.ball) return;
  const double a = p.odometry.theta + p.ball->bearing;
  x_ = p.odometry.x + p.ball->range * std::cos(a);
  y_ = p.odometry.y + p.ball->range * std::sin(a);
  seen_at_ = p.now;
}

namespace {

// Pushes the ball at the opponents' goal: approach a point behind it, then drive through it.
WheelCommand attack(const Perception& p, double bx, double by) {
  const RobotParams& rp = *p.robot;
  const FieldParams& f = *p.field;
  const double speed = rp.max_wheel_speed;
  if (p.ball_in_scoop) return steer_to(p.odometry, f.half_length() + 0.2, 0, speed, rp);
  const double gx = f.half_length(), gy = 0;
  double ux = gx - bx, uy = gy - by;
  const double un = std::hypot(ux, uy);
  if (un < 1e-6) return steer_to(p.odometry, bx, by, speed, rp);
  ux /= un;
  uy /= un;
  const double rx = bx - p.odometry.x, ry = by - p.odometry.y;
  const double rn = std::hypot(rx, ry);
  if (rn < 1e-6 || (rx * ux + ry * uy) / rn > 0.85) return steer_to(p.odometry, bx, by, speed, rp);
  const double back = 0.45;
  double px = bx - ux * back, py = by - uy * back;
  if (rx * ux + ry * uy < 0.1) {
    // The robot is level with the ball or goal-side of it: go round it on the robot's side,
    // rather than through it (which would push the ball towards its own goal).
    const double side = (ux * -ry - uy * -rx) >= 0 ? 1.0 : -1.0;  // which side of the line the robot is
    px = bx - ux * 0.2 - uy * side * 0.5;
    py = by - uy * 0.2 + ux * side * 0.5;
  }
  px = std::clamp(px, -f.half_length() + 0.3, f.half_length() - 0.3);
  py = std::clamp(py, -f.half_width() + 0.3, f.half_width() - 0.3);
  return steer_to(p.odometry, px, py, speed, rp);
}

}  // namespace

ControlOutput ChaseController::control(const Perception& p) {
  ball_.update(p);
  ControlOutput out;
  if (p.kickoff) lost_since_ = p.now;
  if ((ticks_++ + p.self) % kPositionEvery == 0) out.outbox.push_back(position_message(p));
  if (ball_.known(p.now, kBallMemory)) {
    lost_since_ = p.now;
    out.wheels = attack(p, ball_.x(), ball_.y());
  } else if (p.now - lost_since_ < kSearchBeforeHome) {
    out.wheels = rotate(1.5, *p.robot);  // search by rotating in place
  } else if (std::hypot(p.odometry.x - home_x_, p.odometry.y - home_y_) > 0.3) {
    out.wheels = steer_to(p.odometry, home_x_, home_y_, p.robot->max_wheel_speed * 0.8, *p.robot);
  } else {
    out.wheels = rotate(1.5, *p.robot);
  }
  return out;
}

ControlOutput GoalieController::control(const Perception& p) {
  ball_.update(p);
  const FieldParams& f = *p.field;
  const RobotParams& rp = *p.robot;
  ControlOutput out;
  if (ticks_++ % kPositionEvery == 0) out.outbox.push_back(position_message(p));
  const double home_x = -f.half_length() + 0.5;
  const bool known = ball_.known(p.now, kBallMemory);
  // Danger zone: the penalty area and a margin in front of it.
  const bool danger = known && ball_.x() < -f.half_length() + f.penalty_area_depth + 0.8 &&
                      std::abs(ball_.y()) < f.penalty_area_width / 2 + 0.3;
  if (danger) {
    out.wheels = attack(p, ball_.x(), ball_.y());
    return out;
  }
  const double ty = known ? std::clamp(ball_.y() * 0.4, -0.6, 0.6) : 0.0;
  if (std::hypot(p.odometry.x - home_x, p.odometry.y - ty) > 0.2) {
    out.wheels = steer_to(p.odometry, home_x, ty, rp.max_wheel_speed, rp);
  } else if (p.ball) {
    out.wheels = rotate(std::clamp(3.0 * p.ball->bearing, -2.0, 2.0), rp);  // face the ball
  } else {
    out.wheels = rotate(1.2, rp);  // search
  }
  return out;
}

namespace {
// Home spots in the team frame for robots 1..7 (robot 0 of a basic team is the goalie).
constexpr double kHomes[8][2] = {{-3.5, 0.0}, {-2.0, 1.2}, {-2.0, -1.2}, {0.0, 0.0},
                                 {0.0, 1.5},  {0.0, -1.5}, {2.5, 1.5},   {2.5, -1.5}};
}  // namespace

std::unique_ptr<TeamController> make_chase_team(int size) {
  std::vector<std::unique_ptr<RobotController>> robots;
  for (int i = 0; i < size; ++i)
    robots.push_back(std::make_unique<ChaseController>(kHomes[i % 8][0], kHomes[i % 8][1]));
  return std::make_unique<Team>("chase", std::move(robots));
}

std::unique_ptr<TeamController> make_basic_team(int size) {
  std::vector<std::unique_ptr<RobotController>> robots;
  for (int i = 0; i < size; ++i) {
    if (i == 0)
      robots.push_back(std::make_unique<GoalieController>());
    else
      robots.push_back(std::make_unique<ChaseController>(kHomes[i % 8][0], kHomes[i % 8][1],
                                                         i == 1 ? "halfback" : "forward"));
  }
  return std::make_unique<Team>("basic", std::move(robots));
}

std::unique_ptr<TeamController> make_idle_team(int size) {
  std::vector<std::unique_ptr<RobotController>> robots;
  for (int i = 0; i < size; ++i) robots.push_back(std::make_unique<IdleController>());
  return std::make_unique<Team>("idle", std::move(robots));
}

}  // namespace roleswap::sim
