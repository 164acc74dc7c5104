// One robot's soccer controller: perception and teammates' messages in, wheel command, messages and
// an optional role-swap proposal out. No I/O, no clock, no allocation per step: the same object
// runs on a robot, in a simulator and over any transport.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string_view>

#include "roleswap/behaviours/coordination.hpp"
#include "roleswap/behaviours/drive.hpp"
#include "roleswap/behaviours/field.hpp"
#include "roleswap/behaviours/fsm.hpp"
#include "roleswap/behaviours/messages.hpp"
#include "roleswap/behaviours/params.hpp"
#include "roleswap/behaviours/policy.hpp"
#include "roleswap/behaviours/roles.hpp"
#include "roleswap/behaviours/schemas.hpp"
#include "roleswap/behaviours/world_model.hpp"

namespace roleswap::behaviours {

/// The states of the role machines (each role uses a subset; see docs/behaviours.md).
enum class PlayState : std::uint8_t {
  search = 0,    ///< ball unknown: rotate in place
  track,         ///< ball known outside the danger zone: face it
  acquire,       ///< ball in the danger zone: line up behind it facing their goal
  push,          ///< ball in the scoop: push it (goalie, halfback: to the zone boundary; others: to goal)
  dribble,       ///< halfback only: past its zone boundary with the ball still in the scoop: on to goal
  return_home,   ///< go to the homebase
  support,       ///< offensive support: just behind and to one side of the teammate with the ball
  goalie_support,///< halfback only: the goalie is out (sub-state in GoalieSupport)
  neutral,       ///< no role: back off, avoid everyone, never touch the ball
};

std::string_view to_string(PlayState s);

/// What one step produced.
struct ControlOutput {
  DriveCommand drive{};
  Vec2 desired = Vec2::Zero();   ///< the superposed egocentric vector the drive followed (for display)
  Outbox messages{};             ///< coordination messages to broadcast to the team
  std::string_view state = "";   ///< the active FSM state, e.g. "acquire" or "goalie_support.crossing"
  RoleId playing_as = kNoRole;   ///< the behaviour played: the floater shows its sub-role (halfback/forward)
  bool claims_ball = false;      ///< this robot claims the ball (a have-ball true is current)
  std::optional<Assignment> proposal;  ///< a role reassignment to hand to Node::initiate
};

/// Counters of refused input.
struct ControllerStats {
  std::uint32_t messages_accepted = 0;
  std::uint32_t messages_rejected = 0;
  std::uint32_t rejected_by_reason[5] = {};  ///< indexed by Verdict
  std::uint32_t bad_perception = 0;         ///< non-finite poses refused
  std::uint32_t bad_role = 0;               ///< role ids that are neither soccer roles nor kNoRole
  std::uint32_t proposals = 0;
};

class RobotController {
 public:
  /// Throws std::invalid_argument when check_params(params) fails or `self` is outside the team.
  /// `seed` drives the noise schema (print it to replay a run).
  RobotController(const BehaviourParams& params, RobotId self, std::uint64_t seed);

  /// One control step (call it at 10-30 Hz). `current_role` is what the protocol node says this
  /// robot holds now (Node::role()); kNoRole plays the neutral behaviour. `inbox` holds the
  /// teammates' coordination messages received since the last step, in arrival order.
  ControlOutput step(const Perception& perception, RoleId current_role,
                     std::span<const CoordinationMessage> inbox, TimeUs now);

  /// Replaces the swap policy (nullptr: never propose). Not for use inside a step.
  void set_policy(std::unique_ptr<SwapPolicy> policy) { policy_ = std::move(policy); }
  const SwapPolicy* policy() const { return policy_.get(); }

  RobotId self() const { return self_; }
  const BehaviourParams& params() const { return p_; }
  const WorldModel& world() const { return world_; }
  const ControllerStats& stats() const { return stats_; }
  PlayState play_state() const { return fsm_.state(); }
  const GoalieSupport& goalie_support() const { return support_; }
  SubRole floater_sub_role() const { return sub_role_; }
  Side halfback_side() const { return halfback_side_; }
  Vec2 homebase() const { return home_; }

 private:
  enum class Motion : std::uint8_t { follow, face, search, stop };
  struct Behaviour {
    Motion motion = Motion::stop;
    Vec2 desired = Vec2::Zero();
    double speed_limit = 0.0;
    double bearing = 0.0;
    bool acquiring = false;
    std::string_view state = "";
    RoleId playing_as = kNoRole;
  };

  void on_goalie_message(const GoalieMessage& m, TimeUs now);
  void on_role_change(RoleId role, TimeUs now);
  Behaviour play_goalie(TimeUs now);
  Behaviour play_field(RoleId role, TimeUs now);
  Behaviour play_goalie_support(TimeUs now);
  Behaviour play_neutral(TimeUs now);

  // Assemblages shared by the roles.
  Behaviour acquire(const Vec2& push_target_world, double speed, Essential e, RoleId playing);
  Behaviour push_to(const Vec2& target_world, double speed, RoleId playing);
  Behaviour go_to(const Vec2& target_world, double speed, TimeUs now, RoleId playing);
  Behaviour look(TimeUs now, RoleId playing);  // face the ball if known, else search; back off from teammates

  Vec2 avoid_teammates(Essential e, const Vec2& goal) const;  // with the feature switches applied
  Vec2 avoid_teammates_as(RoleId as, Essential e, const Vec2& goal) const;
  void choose_homebase(RoleId role);
  const RoleSpeeds& speeds_for(RoleId role) const;
  double ball_distance() const;

  BehaviourParams p_;
  Field field_;
  RobotId self_;
  WorldModel world_;
  StateMachine<PlayState> fsm_{PlayState::search};
  GoalieSupport support_;
  PenaltyBoxWatcher box_watcher_;
  NoiseSchema noise_;
  std::unique_ptr<SwapPolicy> policy_;
  ControllerStats stats_{};

  RoleId role_ = kNoRole;
  bool started_ = false;
  SubRole sub_role_ = SubRole::halfback;
  Side halfback_side_ = Side::left;
  Vec2 home_ = Vec2::Zero();
  bool claiming_ = false;
  TimeUs last_claim_sent_ = 0;
  TimeUs last_position_sent_ = 0;
  bool sent_position_ = false;
  bool had_scoop_ = false;
  TimeUs lost_control_at_ = INT64_MIN;
  TimeUs last_proposal_at_ = INT64_MIN;
  int search_direction_ = 1;
};

}  // namespace roleswap::behaviours
