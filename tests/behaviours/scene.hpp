// Helpers that build constructed situations for the behaviour tests.
#pragma once

#include "roleswap/behaviours/controller.hpp"
#include "roleswap/behaviours/world_model.hpp"

#include <cmath>
#include <optional>
#include <span>

namespace roleswap::behaviours::testing {

inline Perception perception_at(Vec2 pos, double heading = 0.0) {
  Perception p;
  p.pose = {pos, heading};
  return p;
}

/// A perception in which the ball at `ball` (world) is seen.
inline Perception seeing_ball(Vec2 pos, double heading, Vec2 ball, bool in_scoop = false) {
  Perception p = perception_at(pos, heading);
  const Vec2 ego = to_ego(p.pose, ball);
  p.ball.visible = true;
  p.ball.range = ego.norm();
  p.ball.bearing = std::atan2(ego.y(), ego.x());
  p.ball_in_scoop = in_scoop;
  return p;
}

inline CoordinationMessage position_of(RobotId r, Vec2 pos, RoleId role, TimeUs t, double heading = 0.0) {
  return PositionMessage{t, r, pos, heading, role};
}
inline CoordinationMessage have_ball(RobotId r, RoleId role, bool have, TimeUs t) {
  return HaveBallMessage{t, r, have, role};
}

/// A world model for robot `self` with helpers to place it, the ball and its teammates.
struct Scene {
  BehaviourParams params{};
  WorldModel world;
  TimeUs now = 1'000'000;

  explicit Scene(RobotId self = 1) : world(params, self) {}
  void me(Vec2 pos, RoleId role, double heading = 0.0) { world.perceive(perception_at(pos, heading), role, now); }
  void me_with_ball(Vec2 pos, RoleId role, Vec2 ball, double heading = 0.0) {
    world.perceive(seeing_ball(pos, heading, ball), role, now);
  }
  void mate(RobotId r, Vec2 pos, RoleId role, double heading = 0.0) {
    world.receive(position_of(r, pos, role, now, heading), now);
  }
  void claim(RobotId r, RoleId role, bool have = true) { world.receive(have_ball(r, role, have, now), now); }
};

}  // namespace roleswap::behaviours::testing

namespace roleswap::behaviours::testing {

/// Unicycle kinematics: moves a pose by a drive command for dt seconds.
inline void integrate(Pose& pose, const DriveCommand& c, double dt) {
  pose.position += dt * c.speed * Vec2(std::cos(pose.heading), std::sin(pose.heading));
  pose.heading = wrap_angle(pose.heading + dt * c.turn_rate);
}

/// A controller with a pose, stepped in constructed situations.
struct Player {
  BehaviourParams params;
  RobotController controller;
  Pose pose;
  TimeUs now = 1'000'000;
  ControlOutput last{};

  Player(RobotId self, Vec2 at, double heading = 0.0, BehaviourParams p = {})
      : params(p), controller(params, self, 1234 + self), pose{at, heading} {}

  /// One step; `ball` is seen if given (in the scoop if `scoop`).
  const ControlOutput& step(RoleId role, std::optional<Vec2> ball = std::nullopt, bool scoop = false,
                            std::span<const CoordinationMessage> inbox = {}, TimeUs dt = 50'000) {
    now += dt;
    const Perception p = ball ? seeing_ball(pose.position, pose.heading, *ball, scoop) : perception_at(pose.position, pose.heading);
    last = controller.step(p, role, inbox, now);
    return last;
  }
  /// Steps and moves by the command.
  const ControlOutput& drive(RoleId role, std::optional<Vec2> ball = std::nullopt, bool scoop = false,
                             std::span<const CoordinationMessage> inbox = {}, TimeUs dt = 50'000) {
    step(role, ball, scoop, inbox, dt);
    integrate(pose, last.drive, static_cast<double>(dt) * 1e-6);
    return last;
  }
};

}  // namespace roleswap::behaviours::testing
