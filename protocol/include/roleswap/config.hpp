// Team configuration: who is on the team, which roles exist, which are pinned, and every timeout.
#pragma once

#include <cstdint>

#include "roleswap/types.hpp"

namespace roleswap {

/// Which protocol a node runs. The paper's variants are kept exactly as written so that the model
/// checker and the fuzzer can show what they do and do not guarantee; `hardened` is the default.
enum class Variant : std::uint8_t {
  hardened = 0,        ///< release-before-take, decision once per attempt, safe under every fault.
  paper_resend = 1,    ///< the paper: on missing ACKSWAP resend SWAP to the silent robots.
  paper_rollback = 2,  ///< the paper: on missing ACKSWAP roll everyone back to the previous roles.
};

inline constexpr const char* to_string(Variant v) {
  switch (v) {
    case Variant::hardened: return "hardened";
    case Variant::paper_resend: return "paper-resend";
    case Variant::paper_rollback: return "paper-rollback";
  }
  return "?";
}

/// Every timeout of the protocol. Defaults suit a team on wireless Ethernet (round trips of a few
/// milliseconds, with link-layer retries stretching some to tens of milliseconds).
struct Timing {
  /// How long an initiator waits for the acknowledgements of one phase before resending or giving up.
  TimeUs ack_timeout_us = 100'000;
  /// How long a locked robot waits for progress before it unlocks (or, if it has let go of its role
  /// in the hardened variant, asks the initiator for the outcome again).
  TimeUs lock_timeout_us = 500'000;
  /// How often an unacknowledged SWAP or outcome is resent before the initiator decides without it.
  std::uint8_t max_resends = 3;
  /// After an aborted lock phase, the initiator waits uniformly in [min, max] before trying again.
  TimeUs backoff_min_us = 50'000;
  TimeUs backoff_max_us = 250'000;
  /// How many times an aborted attempt is retried (after back-off) before it is given up.
  std::uint8_t lock_retries = 2;
  /// Hardened only: a robot left without a role (after a restart, or an interrupted swap) starts a
  /// repair attempt after this long (plus up to the same again of jitter).
  TimeUs repair_delay_us = 300'000;
  bool auto_repair = true;
  /// Hardened only: repair attempts a role-less robot starts before it stops and waits, role-less,
  /// for a swap to give it a role (0 = no limit, the default). The explorer sets it to bound the
  /// repair loop, as lock_retries bounds the retry loop.
  std::uint8_t max_repairs = 0;
};

/// A team: N robots (2..16) and M roles (1..N), with optional pins of roles to robots.
struct TeamConfig {
  std::uint16_t team_id = 1;
  std::uint8_t robots = 4;
  std::uint8_t roles = 4;
  Variant variant = Variant::hardened;
  Timing timing{};
  /// pinned_robot[role] is the only robot that may ever hold that role, or kNoRobot.
  std::array<RobotId, kMaxRobots> pinned_robot = filled(kNoRobot);
  /// The roles the robots hold when the team starts.
  Assignment initial = identity_assignment(4);

  static constexpr std::array<RobotId, kMaxRobots> filled(RobotId v) {
    std::array<RobotId, kMaxRobots> a{};
    for (auto& x : a) x = v;
    return a;
  }
  /// Robot i holds role i (robots past `roles` hold none).
  static constexpr Assignment identity_assignment(std::uint8_t roles) {
    Assignment a;
    for (std::uint8_t i = 0; i < roles && i < kMaxRobots; ++i) a[i] = i;
    return a;
  }
};

/// Why an assignment is not valid for a team, or ok.
enum class AssignmentError : std::uint8_t {
  ok = 0,
  role_out_of_range,    ///< a robot is given a role id >= roles
  robot_out_of_range,   ///< a slot past the team size holds a role
  role_held_twice,      ///< two robots are given the same role
  role_unassigned,      ///< some role is given to nobody (a complete assignment is required)
  pin_violated,         ///< a pinned role is given to a robot other than its pin
};

inline constexpr const char* to_string(AssignmentError e) {
  switch (e) {
    case AssignmentError::ok: return "ok";
    case AssignmentError::role_out_of_range: return "role out of range";
    case AssignmentError::robot_out_of_range: return "robot out of range";
    case AssignmentError::role_held_twice: return "role held twice";
    case AssignmentError::role_unassigned: return "role unassigned";
    case AssignmentError::pin_violated: return "pinned role moved";
  }
  return "?";
}

/// Checks that every role is given to exactly one robot of the team and that pins are respected.
/// (`require_complete = false` accepts roles given to nobody: used for holdings, which crashes shrink.)
inline constexpr AssignmentError check_assignment(const TeamConfig& cfg, const Assignment& a,
                                                  bool require_complete = true) {
  std::uint32_t seen = 0;
  for (std::size_t r = 0; r < kMaxRobots; ++r) {
    const RoleId role = a[r];
    if (role == kNoRole) continue;
    if (r >= cfg.robots) return AssignmentError::robot_out_of_range;
    if (role >= cfg.roles) return AssignmentError::role_out_of_range;
    if (seen & (1u << role)) return AssignmentError::role_held_twice;
    seen |= 1u << role;
    if (cfg.pinned_robot[role] != kNoRobot && cfg.pinned_robot[role] != r)
      return AssignmentError::pin_violated;
  }
  if (require_complete && seen != (cfg.roles >= 32 ? ~0u : (1u << cfg.roles) - 1u))
    return AssignmentError::role_unassigned;
  return AssignmentError::ok;
}

/// Why a team configuration is unusable, or nullptr when it is fine.
inline constexpr const char* check_config(const TeamConfig& cfg) {
  if (cfg.robots < kMinRobots || cfg.robots > kMaxRobots) return "robots must be between 2 and 16";
  if (cfg.roles < 1 || cfg.roles > cfg.robots) return "roles must be between 1 and the number of robots";
  if (cfg.variant != Variant::hardened && cfg.variant != Variant::paper_resend &&
      cfg.variant != Variant::paper_rollback)
    return "unknown variant";
  for (std::size_t role = 0; role < kMaxRobots; ++role) {
    const RobotId pin = cfg.pinned_robot[role];
    if (pin == kNoRobot) continue;
    if (role >= cfg.roles) return "a pin names a role outside the team's roles";
    if (pin >= cfg.robots) return "a pin names a robot outside the team";
  }
  if (check_assignment(cfg, cfg.initial) != AssignmentError::ok)
    return "the initial assignment is not a valid complete assignment";
  const Timing& t = cfg.timing;
  if (t.ack_timeout_us <= 0 || t.lock_timeout_us <= 0) return "timeouts must be positive";
  if (t.lock_timeout_us <= t.ack_timeout_us) return "lock_timeout must exceed ack_timeout";
  if (t.backoff_min_us < 0 || t.backoff_max_us < t.backoff_min_us) return "bad back-off range";
  if (t.repair_delay_us <= 0) return "repair_delay must be positive";
  return nullptr;
}

}  // namespace roleswap
