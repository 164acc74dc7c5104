// The four soccer roles as protocol role ids, their names and their rank in the team's hierarchy.
#pragma once

#include <cstdint>
#include <string_view>

#include "roleswap/config.hpp"
#include "roleswap/types.hpp"

namespace roleswap::behaviours {

/// The paper's roles (section IV). The ids double as the hierarchy rank of sections VI.A and VI.B:
/// a smaller id outranks a larger one (goalie > halfback > floater > forward). With the protocol's
/// identity initial assignment robot i starts as role i, so robot 0 is the goalie.
namespace role {
inline constexpr RoleId goalie = 0;
inline constexpr RoleId halfback = 1;
inline constexpr RoleId floater = 2;
inline constexpr RoleId forward = 3;
}  // namespace role

/// Number of soccer roles.
inline constexpr std::uint8_t kSoccerRoles = 4;

inline constexpr bool is_soccer_role(RoleId r) { return r < kSoccerRoles; }

inline constexpr std::string_view role_name(RoleId r) {
  switch (r) {
    case role::goalie: return "goalie";
    case role::halfback: return "halfback";
    case role::floater: return "floater";
    case role::forward: return "forward";
    case kNoRole: return "none";
    default: return "invalid";
  }
}

/// True when a player in role `a` ranks above one in role `b` (kNoRole ranks below everyone).
inline constexpr bool outranks(RoleId a, RoleId b) {
  if (!is_soccer_role(a)) return false;
  if (!is_soccer_role(b)) return true;
  return a < b;
}

/// The protocol configuration of a soccer team: four roles, the goalie pinned to `goalie_robot`,
/// robot i starting in role i (robots past the fourth start without a role).
inline TeamConfig soccer_team_config(std::uint8_t robots = 4, RobotId goalie_robot = 0) {
  TeamConfig cfg;
  cfg.robots = robots;
  cfg.roles = kSoccerRoles;
  cfg.pinned_robot[role::goalie] = goalie_robot;
  cfg.initial = TeamConfig::identity_assignment(kSoccerRoles);
  if (goalie_robot != 0 && goalie_robot < robots) {
    // Swap robot 0 and the goalie's robot so the pin holds from the start.
    const RoleId displaced = cfg.initial[goalie_robot];
    cfg.initial[goalie_robot] = role::goalie;
    cfg.initial[0] = displaced;
  }
  return cfg;
}

}  // namespace roleswap::behaviours
