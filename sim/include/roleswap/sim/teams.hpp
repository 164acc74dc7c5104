// Built-in teams, so that matches run without the behaviours library:
//   "chase"  every robot chases the ball and pushes it at the opponents' goal;
//   "basic"  the paper's individual roles without collaboration (as in 2000): robot 0 is a goalie
//            that stays near its goal and clears balls that come close, the others chase;
//   "idle"   robots stand still (for tests and calibration).
// The controllers work only from their Perception (odometry and camera), never from true state.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "roleswap/sim/controller.hpp"

namespace roleswap::sim {

/// Differential-drive steering towards a point in the team frame: turns in place when the point
/// is well off the heading, otherwise drives forward with a proportional turn. Only forward motion
/// (a trailer jack-knifes when reversing).
WheelCommand steer_to(const Pose2& pose, double tx, double ty, double speed, const RobotParams& robot);
/// Rotation in place at `rate` rad/s (positive CCW).
WheelCommand rotate(double rate, const RobotParams& robot);

/// Tracks the ball in the team frame from detections and odometry, forgetting it after a while.
class BallTracker {
 public:
  void update(const Perception& p);
  bool known(TimeUs now, TimeUs max_age) const { return seen_at_ && now - *seen_at_ <= max_age; }
  double x() const { return x_; }
  double y() const { return y_; }
  std::optional<TimeUs> seen_at() const { return seen_at_; }

 private:
  double x_ = 0, y_ = 0;
  std::optional<TimeUs> seen_at_;
};

/// Chases the ball: gets behind it on the line from the opponents' goal, then pushes it there.
/// Searches by rotating in place when the ball is lost, and goes to its home spot after a while.
class ChaseController : public RobotController {
 public:
  ChaseController(double home_x, double home_y, std::string role = "chaser")
      : home_x_(home_x), home_y_(home_y), role_(std::move(role)) {}
  ControlOutput control(const Perception& p) override;
  std::string role() const override { return role_; }

 private:
  double home_x_, home_y_;
  std::string role_;
  BallTracker ball_;
  TimeUs lost_since_ = 0;
  int ticks_ = 0;
};

/// Stays on its goal line between the ball and the goal; clears a ball inside its danger zone.
class GoalieController : public RobotController {
 public:
  ControlOutput control(const Perception& p) override;
  std::string role() const override { return "goalie"; }

 private:
  BallTracker ball_;
  int ticks_ = 0;
};

/// Stands still.
class IdleController : public RobotController {
 public:
  ControlOutput control(const Perception&) override { return {}; }
  std::string role() const override { return "idle"; }
};

std::unique_ptr<TeamController> make_chase_team(int size);
std::unique_ptr<TeamController> make_basic_team(int size);
std::unique_ptr<TeamController> make_idle_team(int size);

}  // namespace roleswap::sim
