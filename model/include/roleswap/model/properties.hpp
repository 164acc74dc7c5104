// The properties roleswap-check decides, named as in docs/protocol.md.
#pragma once

#include <cstdint>
#include <string>

#include "roleswap/model/cluster.hpp"

namespace roleswap::model {

enum class Property : std::uint8_t {
  S1,                ///< exclusive roles (and pins) in every state
  S2,                ///< valid (hardened, M = N, no repair pending: complete) assignment when quiet
  S3,                ///< no stale message acted upon
  deadlock,          ///< some robot is busy and no protocol step (delivery, timer, time) is possible
  L1,                ///< every busy robot eventually returns to idle (fair cycles)
  L2,                ///< every fair run without further faults ends quiet (no livelock)
  sometimes_commit,  ///< non-triviality: some swap commits
  sometimes_roles_move,  ///< non-triviality: every unpinned role changes hands at least once
  determinism,       ///< --check-determinism: re-executing a step gives the same successor
};
inline constexpr std::size_t kPropertyCount = 9;

inline const char* to_string(Property p) {
  switch (p) {
    case Property::S1: return "S1";
    case Property::S2: return "S2";
    case Property::S3: return "S3";
    case Property::deadlock: return "deadlock";
    case Property::L1: return "L1";
    case Property::L2: return "L2";
    case Property::sometimes_commit: return "sometimes-commit";
    case Property::sometimes_roles_move: return "sometimes-roles-move";
    case Property::determinism: return "determinism";
  }
  return "?";
}
inline const char* describe(Property p) {
  switch (p) {
    case Property::S1: return "exclusive roles: no role held by two robots, pinned roles only by their pin";
    case Property::S2: return "valid assignment when quiet (complete for hardened, M = N, no repair pending)";
    case Property::S3: return "no stale message acted upon";
    case Property::deadlock: return "no state where a robot is busy and no delivery or timer can happen";
    case Property::L1: return "every lock is eventually released (no fair cycle keeping a robot busy)";
    case Property::L2: return "progress once faults stop (no fair cycle at all: every fair run ends quiet)";
    case Property::sometimes_commit: return "some swap commits";
    case Property::sometimes_roles_move: return "every unpinned role changes hands at least once";
    case Property::determinism: return "re-executing a transition gives the same successor";
  }
  return "?";
}

// ---- the safety properties on the robots' states (shared with the fuzzer, fuzz/engine.hpp) ------
// S3 is judged per delivery, in the step itself (step.hpp judge_staleness).

/// S1 on the roles the robots hold: no role held twice, pinned roles only by their pin.
inline bool exclusive_roles(const TeamConfig& cfg, const Assignment& holdings) {
  return check_assignment(cfg, holdings, /*require_complete=*/false) == AssignmentError::ok;
}

/// A robot is in an attempt (so the team is not quiet) unless it is idle or backing off.
inline bool in_attempt(const NodeState& s) { return s.phase != Phase::idle && s.phase != Phase::backoff; }

/// A role-less robot with its timer armed, idle (its repair is due) or backing off (its retry carries
/// a complete plan; a restarted robot may start an ordinary swap before its repair timer fires): the
/// team is not settled yet, so S2 does not ask for a complete assignment. Also an idle role-less
/// robot that made repair attempts and stopped at Timing::max_repairs (the explorer's bound on the
/// repair loop; without the bound it would try again).
inline bool repair_pending(const NodeState& s) {
  if (s.role != kNoRole) return false;
  if (s.phase == Phase::idle) return s.deadline != kNever || s.repairs != 0;
  return s.phase == Phase::backoff && s.deadline != kNever;
}

/// S2 on a quiet team: a valid assignment, complete for hardened teams with M = N and no repair pending.
inline bool valid_assignment(const TeamConfig& cfg, const Assignment& holdings, bool any_repair_pending) {
  const bool complete = cfg.variant == Variant::hardened && cfg.roles == cfg.robots && !any_repair_pending;
  return check_assignment(cfg, holdings, complete) == AssignmentError::ok;
}

// ---- the same on a World ---------------------------------------------------------------------------
// Through TeamFacts: what the properties read of each robot, as bit masks, so that the explorer's
// cached steps (Cluster::apply_cached) decide a successor's properties from its parent's facts and
// the stepping robot's new ones, without the successor's World, by the same definitions.

/// The facts the properties read of one robot.
struct RobotFacts {
  RoleId role = kNoRole;
  bool in_attempt = false, repair_pending = false, busy = false, armed = false;
};
inline RobotFacts facts_of(const NodeState& s) {
  return {s.role, in_attempt(s), repair_pending(s), s.phase != Phase::idle, s.deadline != kNever};
}

/// The facts of a team, and how many messages are in flight (records: copies do not matter here).
struct TeamFacts {
  Assignment holdings{};
  std::uint16_t in_attempt = 0, repair_pending = 0, busy = 0, armed = 0;
  std::uint8_t nmsg = 0;
  void set(RobotId r, const RobotFacts& f) {
    const auto bit = static_cast<std::uint16_t>(1u << r), keep = static_cast<std::uint16_t>(~bit);
    holdings[r] = f.role;
    in_attempt = static_cast<std::uint16_t>((in_attempt & keep) | (f.in_attempt ? bit : 0));
    repair_pending = static_cast<std::uint16_t>((repair_pending & keep) | (f.repair_pending ? bit : 0));
    busy = static_cast<std::uint16_t>((busy & keep) | (f.busy ? bit : 0));
    armed = static_cast<std::uint16_t>((armed & keep) | (f.armed ? bit : 0));
  }
};
inline TeamFacts facts_of(const World& w) {
  TeamFacts t;
  for (RobotId r = 0; r < w.robots; ++r) t.set(r, facts_of(w.node[r]));
  t.nmsg = w.nmsg;
  return t;
}

/// Quiet (S2): nothing in flight and no robot in an attempt.
inline bool quiet(const TeamFacts& t) { return t.nmsg == 0 && t.in_attempt == 0; }
inline bool quiet(const World& w) { return w.nmsg == 0 && quiet(facts_of(w)); }
inline bool repair_pending(const World& w) { return facts_of(w).repair_pending != 0; }

/// S1 on one state.
inline bool exclusive_roles(const TeamConfig& cfg, const TeamFacts& t) { return exclusive_roles(cfg, t.holdings); }
inline bool exclusive_roles(const TeamConfig& cfg, const World& w) { return exclusive_roles(cfg, w.holdings()); }

/// S2 on one state (vacuously true when the state is not quiet).
inline bool valid_when_quiet(const TeamConfig& cfg, const TeamFacts& t) {
  if (!quiet(t)) return true;
  return valid_assignment(cfg, t.holdings, t.repair_pending != 0);
}
template <class NodeT>
bool valid_when_quiet(const Cluster<NodeT>& c, const World& w) {
  return w.nmsg != 0 || valid_when_quiet(c.team(), facts_of(w));  // (a message in flight: not quiet)
}

/// A robot is busy when it is in any phase but idle (locked, released, initiating, backing off).
inline std::uint16_t busy_mask(const World& w) { return facts_of(w).busy; }

/// Bit of liveness_mask() set when the state is not at rest: a message is in flight, a timer is armed
/// or a robot is busy. (The explorer handles at most 15 robots, so bit 15 is free.)
inline constexpr std::uint16_t kNotAtRest = 1u << 15;

/// What the liveness check keeps per state: busy_mask() plus kNotAtRest. L2 looks for fair cycles
/// among states not at rest only: under `bounded` timing an idle team lets time pass forever (a
/// self-loop), which is the quiet end L2 asks for, not a failure to reach it.
inline std::uint16_t liveness_mask(const TeamFacts& t) {
  std::uint16_t m = t.busy;
  if (m != 0 || t.armed != 0 || t.nmsg != 0) m = static_cast<std::uint16_t>(m | kNotAtRest);
  return m;
}
inline std::uint16_t liveness_mask(const World& w) { return liveness_mask(facts_of(w)); }

}  // namespace roleswap::model
