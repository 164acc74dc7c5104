// What one robot believes about the game: its own pose, the ball, its teammates (from position and
// have-ball messages). Perceptual schemas read it. Fixed size, no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "roleswap/behaviours/geometry.hpp"
#include "roleswap/behaviours/messages.hpp"
#include "roleswap/behaviours/params.hpp"
#include "roleswap/types.hpp"

namespace roleswap::behaviours {

/// What the robot's vision says about the ball this step.
struct BallPercept {
  bool visible = false;  ///< seen in this frame
  double range = 0.0;    ///< m, egocentric, when visible
  double bearing = 0.0;  ///< rad, egocentric (counter-clockwise from ahead), when visible
  /// When not visible: the last known world position and how old it is (from the robot's own
  /// tracker or a teammate); ignored when older than CoordinationParams::ball_memory_us.
  bool remembered = false;
  Vec2 last_world = Vec2::Zero();
  TimeUs age_us = 0;
};

/// One control step's input from the robot's sensors and localisation.
struct Perception {
  Pose pose{};               ///< own pose estimate, world frame
  BallPercept ball{};
  bool ball_in_scoop = false;///< the ball sits in the scoop (tight control)
};

/// A teammate as last heard of.
struct Teammate {
  bool heard = false;
  TimeUs heard_at = 0;       ///< receipt time (our clock) of the last position message
  TimeUs sent_at = 0;        ///< the sender's time of that message (orders its messages)
  Vec2 position = Vec2::Zero();
  double heading = 0.0;
  RoleId role = kNoRole;
  bool claim_heard = false;  ///< a have-ball message has arrived
  bool claims_ball = false;  ///< last have-ball said true
  TimeUs claim_at = 0;       ///< receipt time of that have-ball
  TimeUs claim_sent_at = 0;
  RoleId claim_role = kNoRole;
};

/// Why an incoming message was refused, or accepted.
enum class Verdict : std::uint8_t {
  accepted = 0,
  from_self,       ///< names this robot as sender
  unknown_robot,   ///< sender outside the team
  bad_value,       ///< a role out of range, an unknown enum value, a non-finite number
  stale,           ///< older (sender's clock) than what this robot already has from the sender
};

inline constexpr std::string_view to_string(Verdict v) {
  switch (v) {
    case Verdict::accepted: return "accepted";
    case Verdict::from_self: return "from self";
    case Verdict::unknown_robot: return "unknown robot";
    case Verdict::bad_value: return "bad value";
    case Verdict::stale: return "stale";
  }
  return "?";
}

class WorldModel {
 public:
  WorldModel(const BehaviourParams& p, RobotId self);

  /// Takes in this step's perception. A non-finite pose is refused (the previous one is kept and
  /// false returned); a non-finite or negative ball range counts as not seen.
  bool perceive(const Perception& p, RoleId role, TimeUs now);
  /// Takes in a teammate's message. Goalie messages are only checked here (the controller acts on them).
  Verdict receive(const CoordinationMessage& m, TimeUs now);

  RobotId self() const { return self_; }
  std::uint8_t team_size() const { return team_size_; }
  RoleId role() const { return role_; }
  const Pose& pose() const { return pose_; }
  TimeUs now() const { return now_; }

  bool ball_known() const { return ball_known_; }
  bool ball_visible() const { return ball_visible_; }
  Vec2 ball() const { return ball_; }  ///< world frame; meaningful when ball_known()
  bool ball_in_scoop() const { return in_scoop_; }

  /// Heard from within the teammate timeout.
  bool fresh(RobotId r) const;
  const Teammate& teammate(RobotId r) const { return mates_[r]; }
  /// Its claim on the ball is current (said true, within the claim timeout).
  bool claim_current(RobotId r) const;
  /// The teammate (not self) holding a current claim, the highest-ranked if several; kNoRobot if none.
  RobotId claim_holder() const;
  /// The fresh teammate (not self) last heard playing `role`; kNoRobot if none.
  RobotId teammate_in_role(RoleId role) const;

  /// For tests and tools: set a teammate directly.
  Teammate& mutable_teammate(RobotId r) { return mates_[r]; }

 private:
  CoordinationParams c_;       // copied, so that a WorldModel (and a controller) can be moved
  double scoop_ball_offset_;
  RobotId self_;
  std::uint8_t team_size_;
  RoleId role_ = kNoRole;
  Pose pose_{};
  TimeUs now_ = 0;
  bool ball_known_ = false, ball_visible_ = false, in_scoop_ = false;
  Vec2 ball_ = Vec2::Zero();
  std::array<Teammate, kMaxRobots> mates_{};
};

/// Perceptual schemas: egocentric positions of what matters, read from the world model.
namespace perceive {
Vec2 ball(const WorldModel& w);                        ///< meaningful when w.ball_known()
Vec2 point(const WorldModel& w, const Vec2& world);    ///< any world point (homebases, zone targets)
Vec2 our_goal(const WorldModel& w, const FieldParams& f);
Vec2 their_goal(const WorldModel& w, const FieldParams& f);
Vec2 teammate(const WorldModel& w, RobotId r);         ///< meaningful when w.fresh(r)
}  // namespace perceive

}  // namespace roleswap::behaviours
