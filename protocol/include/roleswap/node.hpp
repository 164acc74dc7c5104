// The role-swap state machine: one robot's side of the LOCK / ACKLOCK / SWAP / ACKSWAP protocol.
//
// Sans-I/O in the manner of etcd's raft: the host feeds it received messages, timer ticks (with the
// current time) and requests to initiate a swap; it returns the messages to send, the next deadline
// and events. It reads no clock, owns no thread or socket, never allocates and has no global state.
// A Node is a small value (a config pointer plus NodeState, at most 64 bytes): copy it, compare it,
// hash it; the model checker stores millions of NodeStates.
//
// The protocol and the reasons behind every rule are in docs/protocol.md; this file is its code.
#pragma once

#include <cstddef>
#include <cstdint>

#include "roleswap/config.hpp"
#include "roleswap/fixed_vector.hpp"
#include "roleswap/hash.hpp"
#include "roleswap/message.hpp"
#include "roleswap/rng.hpp"
#include "roleswap/types.hpp"

// Fault points for the chaos fuzzer (FoundationDB's BUGGIFY): `false` in every normal build, so the
// sites below compile away; a fuzzer build defines ROLESWAP_FAULT_POINTS and gets the decider from
// fuzz/include/roleswap/fuzz/fault_points.hpp (outside the core).
#if defined(ROLESWAP_FAULT_POINTS)
#include "roleswap/fuzz/fault_points.hpp"
#elif !defined(ROLESWAP_FAULT_POINT)
#define ROLESWAP_FAULT_POINT(site) false
#endif

namespace roleswap {

/// Where a node is in the protocol. A node is a participant in someone's attempt, or the initiator of
/// its own, or neither.
enum class Phase : std::uint8_t {
  idle = 0,          ///< in no attempt (a timer may be armed: hardened repair of a missing role)
  backoff = 1,       ///< idle; its own attempt was aborted and is retried when the timer fires
  locked = 2,        ///< participant: locked by `attempt`, still holding its role
  released = 3,      ///< participant (hardened): has let go of its old role; waits for the outcome
  locking = 4,       ///< initiator: LOCK sent, collecting ACKLOCK
  swapping = 5,      ///< initiator: SWAP sent, collecting ACKSWAP
  committing = 6,    ///< initiator (hardened): decided commit, collecting ACKCOMMIT
  rolling_back = 7,  ///< initiator (hardened): decided roll-back, collecting ACKABORT
};

inline constexpr const char* to_string(Phase p) {
  switch (p) {
    case Phase::idle: return "idle";
    case Phase::backoff: return "backoff";
    case Phase::locked: return "locked";
    case Phase::released: return "released";
    case Phase::locking: return "locking";
    case Phase::swapping: return "swapping";
    case Phase::committing: return "committing";
    case Phase::rolling_back: return "rolling-back";
  }
  return "?";
}

inline constexpr bool is_initiator_phase(Phase p) {
  return p == Phase::locking || p == Phase::swapping || p == Phase::committing || p == Phase::rolling_back;
}

/// Why a message or a request was refused. Every refusal is reported as an event, so hosts count them.
enum class Reject : std::uint8_t {
  none = 0,
  wrong_team,        ///< the message names another team
  unknown_robot,     ///< a robot id outside the team
  not_for_me,        ///< addressed to another robot
  from_self,         ///< claims to come from this robot
  bad_type,          ///< unknown message type, or one this variant does not use
  inconsistent,      ///< fields contradict each other (e.g. a LOCK whose attempt names another initiator)
  role_out_of_range, ///< a role id outside the team's roles
  invalid_plan,      ///< a SWAP whose assignment is not valid for the team
  not_locked,        ///< a message of an attempt that this robot is not taking part in
  other_attempt,     ///< locked by a different attempt
  stale_attempt,     ///< an attempt not above the highest one this robot has accepted
  busy,              ///< a LOCK while locked or initiating
  not_initiator,     ///< a reply to an attempt this robot is not running
  duplicate,         ///< an acknowledgement already counted
  wrong_phase,       ///< a reply that does not belong to the current phase
  // Reasons that initiate() returns:
  invalid_proposal,  ///< the proposed assignment is not valid for the team
  backing_off,       ///< the previous attempt is waiting to retry
  exhausted,         ///< attempt numbers are used up (only reachable by forged messages)
};
inline constexpr std::uint8_t kRejectCount = 19;

inline constexpr const char* to_string(Reject r) {
  switch (r) {
    case Reject::none: return "none";
    case Reject::wrong_team: return "wrong-team";
    case Reject::unknown_robot: return "unknown-robot";
    case Reject::not_for_me: return "not-for-me";
    case Reject::from_self: return "from-self";
    case Reject::bad_type: return "bad-type";
    case Reject::inconsistent: return "inconsistent";
    case Reject::role_out_of_range: return "role-out-of-range";
    case Reject::invalid_plan: return "invalid-plan";
    case Reject::not_locked: return "not-locked";
    case Reject::other_attempt: return "other-attempt";
    case Reject::stale_attempt: return "stale-attempt";
    case Reject::busy: return "busy";
    case Reject::not_initiator: return "not-initiator";
    case Reject::duplicate: return "duplicate";
    case Reject::wrong_phase: return "wrong-phase";
    case Reject::invalid_proposal: return "invalid-proposal";
    case Reject::backing_off: return "backing-off";
    case Reject::exhausted: return "exhausted";
  }
  return "?";
}

enum class EventKind : std::uint8_t {
  role_taken,        ///< `role` is now held by this robot
  role_released,     ///< `role` is no longer held by this robot
  locked,            ///< participant: locked by `attempt`
  unlocked,          ///< participant: unlocked; detail = UnlockCause
  swap_started,      ///< initiator: `attempt` sent its LOCKs
  swap_committed,    ///< initiator: `attempt` decided to commit (paper: every ACKSWAP arrived)
  swap_aborted,      ///< initiator: `attempt` gave up; detail = AbortCause; `retry` if it will try again
  swap_rolled_back,  ///< initiator: `attempt` decided to roll back
  swap_settled,      ///< initiator (hardened): every robot acknowledged the outcome (`retry` = 0 if gave up)
  message_rejected,  ///< a received message was refused; detail = Reject, `msg` its type, `peer` its sender
};
inline constexpr std::uint8_t kEventKindCount = 10;

inline constexpr const char* to_string(EventKind k) {
  switch (k) {
    case EventKind::role_taken: return "role-taken";
    case EventKind::role_released: return "role-released";
    case EventKind::locked: return "locked";
    case EventKind::unlocked: return "unlocked";
    case EventKind::swap_started: return "swap-started";
    case EventKind::swap_committed: return "swap-committed";
    case EventKind::swap_aborted: return "swap-aborted";
    case EventKind::swap_rolled_back: return "swap-rolled-back";
    case EventKind::swap_settled: return "swap-settled";
    case EventKind::message_rejected: return "message-rejected";
  }
  return "?";
}

enum class UnlockCause : std::uint8_t { completed = 1, aborted = 2, timeout = 3 };
enum class AbortCause : std::uint8_t {
  lock_timeout = 1,  ///< not every ACKLOCK arrived in time
  contention = 2,    ///< a robot refused the lock (NACK)
  preempted = 3,     ///< locked by another robot's attempt while backing off
  swap_unacked = 4,  ///< paper-resend: SWAP resent max_resends times without every ACKSWAP
  nothing_to_do = 5, ///< a repair attempt found every role already held
  conflicting_holdings = 6, ///< a repair attempt found a role reported twice (never under S1)
  exhausted = 7,     ///< attempt numbers are used up (only reachable by forged messages)
};

struct Event {
  EventKind kind = EventKind::role_taken;
  RoleId role = kNoRole;
  std::uint8_t detail = 0;
  MsgType msg = MsgType::lock;
  RobotId peer = kNoRobot;
  bool retry = false;
  Attempt attempt{};
};

/// What one step produced. The host must persist node.durable() before sending `messages` whenever
/// `persist` is set (hardened only), exactly as raft asks for its HardState.
struct Output {
  static constexpr std::size_t kMaxMessages = 2 * kMaxRobots;
  static constexpr std::size_t kMaxEvents = 8;
  FixedVector<Message, kMaxMessages> messages;
  FixedVector<Event, kMaxEvents> events;
  bool persist = false;
  void clear() {
    messages.clear();
    events.clear();
    persist = false;
  }
};

/// The part of a node that must survive a crash (hardened). Everything else is volatile: a restarted
/// robot holds no role and takes part in no attempt.
struct Durable {
  std::uint16_t incarnation = 0;
  Attempt promised{};      ///< the highest attempt accepted; older LOCKs are refused forever
  Attempt last_decided{};  ///< the last attempt this robot decided as initiator
  bool last_committed = false;
  friend constexpr bool operator==(const Durable& a, const Durable& b) {
    return a.incarnation == b.incarnation && a.promised == b.promised &&
           a.last_decided == b.last_decided && a.last_committed == b.last_committed;
  }
};

/// All of a node's dynamic state: plain data with a canonical byte encoding.
struct NodeState {
  TimeUs deadline = kNever;   ///< the one timer; kNever when unarmed
  Attempt attempt{};          ///< the attempt this robot last joined or started (hardened: its promise)
  Attempt last_decided{};     ///< initiator: the last attempt it decided (answers late queries)
  std::uint32_t seq = 0;      ///< hardened: highest attempt number heard of (Lamport); paper: own counter
  std::uint32_t rng = 1;      ///< back-off jitter generator (xorshift32)
  std::uint16_t incarnation = 0;
  std::uint16_t acks = 0;     ///< initiator: robots that answered the current phase (bit per robot)
  RobotId self = kNoRobot;
  RoleId role = kNoRole;      ///< the role held now, or kNoRole
  RoleId role_before = kNoRole;  ///< the role held when the current attempt began (for roll-back)
  Phase phase = Phase::idle;
  std::uint8_t resends = 0;   ///< resends done in the current phase
  std::uint8_t retries_left = 0;
  std::uint8_t flags = 0;     ///< kFlag* below
  std::uint8_t repairs = 0;   ///< repair attempts since it last held a role (counted only under max_repairs)
  Assignment plan{};          ///< the attempt's assignment (initiator: proposal; participant: SWAP's)

  static constexpr std::uint8_t kFlagRepair = 1;         ///< current attempt is a repair
  static constexpr std::uint8_t kFlagLastCommitted = 2;  ///< last_decided was a commit
  static constexpr std::uint8_t kFlagOutcomeApplied = 4; ///< participant applied attempt's outcome

  static constexpr std::size_t kEncodedSize = 8 + 2 * 7 + 4 + 4 + 2 + 2 + 8 + kMaxRobots;

  /// Canonical little-endian encoding: equal states encode equally on every platform.
  constexpr void encode(std::uint8_t* out) const {
    std::size_t i = 0;
    auto put = [&](std::uint64_t v, int bytes) {
      for (int b = 0; b < bytes; ++b) out[i++] = static_cast<std::uint8_t>(v >> (8 * b));
    };
    auto put_attempt = [&](const Attempt& a) {
      put(a.seq, 4);
      put(a.incarnation, 2);
      put(a.initiator, 1);
    };
    put(static_cast<std::uint64_t>(deadline), 8);
    put_attempt(attempt);
    put_attempt(last_decided);
    put(seq, 4);
    put(rng, 4);
    put(incarnation, 2);
    put(acks, 2);
    put(self, 1);
    put(role, 1);
    put(role_before, 1);
    put(static_cast<std::uint8_t>(phase), 1);
    put(resends, 1);
    put(retries_left, 1);
    put(flags, 1);
    put(repairs, 1);
    for (std::size_t r = 0; r < kMaxRobots; ++r) put(plan[r], 1);
  }
  constexpr std::uint64_t hash() const {
    std::uint8_t bytes[kEncodedSize] = {};
    encode(bytes);
    return stable_hash(bytes, kEncodedSize);
  }
  friend constexpr bool operator==(const NodeState& a, const NodeState& b) {
    return a.deadline == b.deadline && a.attempt == b.attempt && a.last_decided == b.last_decided &&
           a.seq == b.seq && a.rng == b.rng && a.incarnation == b.incarnation && a.acks == b.acks &&
           a.self == b.self && a.role == b.role && a.role_before == b.role_before &&
           a.phase == b.phase && a.resends == b.resends && a.retries_left == b.retries_left &&
           a.flags == b.flags && a.repairs == b.repairs && a.plan == b.plan;
  }
  friend constexpr bool operator!=(const NodeState& a, const NodeState& b) { return !(a == b); }
};
static_assert(sizeof(NodeState) <= 64, "a node's state must stay within 64 bytes");

class Node {
 public:
  /// A robot at team start, holding cfg.initial[self]. `cfg` must outlive the node (it is shared by
  /// every node of the team, and is not part of the node's value).
  Node(const TeamConfig& cfg, RobotId self, std::uint64_t seed) : cfg_(&cfg) {
    s_.self = self;
    s_.role = cfg.initial[self];
    s_.role_before = s_.role;
    s_.rng = Xorshift32::seed_state(seed ^ (std::uint64_t{self} << 56));
  }
  /// Rebuilds a node from a stored state (the model checker keeps NodeStates, not Nodes).
  Node(const TeamConfig& cfg, const NodeState& state) : cfg_(&cfg), s_(state) {}

  /// A robot restarted after a crash: it holds no role, takes part in nothing, and has a new
  /// incarnation. The hardened variant keeps what `durable` says; the paper's variants had no stable
  /// storage and start from nothing (their attempt counter restarts at zero). The host persists
  /// durable() of the new node before it sends anything.
  static Node restarted(const TeamConfig& cfg, RobotId self, const Durable& durable, std::uint64_t seed,
                        TimeUs now) {
    Node n(cfg, self, seed);
    n.s_.role = kNoRole;
    n.s_.role_before = kNoRole;
    n.s_.incarnation = static_cast<std::uint16_t>(durable.incarnation + 1);
    if (cfg.variant == Variant::hardened) {
      n.s_.attempt = durable.promised;
      n.s_.last_decided = durable.last_decided;
      if (durable.last_committed) n.s_.flags |= NodeState::kFlagLastCommitted;
      n.s_.seq = durable.promised.seq > durable.last_decided.seq ? durable.promised.seq
                                                                  : durable.last_decided.seq;
      n.arm_repair_if_roleless(now);
    }
    return n;
  }

  // ---- inputs -----------------------------------------------------------------------------------

  /// A message arrived. Anything that does not fit is refused with a reason (an event), and changes
  /// nothing else.
  void receive(const Message& m, TimeUs now, Output& out) {
    const Reject header = check_header(m);
    if (header != Reject::none) return reject(out, m, header);
    if (hardened()) bump_seq(m.attempt.seq);
    if (sent_by_initiator(m.type))
      on_initiator_message(m, now, out);
    else
      on_reply(m, now, out);
  }

  /// Time passed. Fires the timer when `now` has reached the deadline; otherwise does nothing.
  void tick(TimeUs now, Output& out) {
    if (s_.deadline == kNever || (now < s_.deadline && !ROLESWAP_FAULT_POINT(timer_early))) return;
    s_.deadline = kNever;
    on_timer(now, out);
  }

  /// Asks this robot to initiate a reassignment to `proposal` (a complete assignment: every role to
  /// exactly one robot, pins respected). Returns Reject::none when the attempt started.
  Reject initiate(const Assignment& proposal, TimeUs now, Output& out) {
    if (s_.phase == Phase::backoff) return Reject::backing_off;
    if (s_.phase != Phase::idle) return Reject::busy;
    if (check_assignment(*cfg_, proposal) != AssignmentError::ok) return Reject::invalid_proposal;
    if (highest_seq() == UINT32_MAX) return Reject::exhausted;
    s_.plan = proposal;
    s_.flags &= static_cast<std::uint8_t>(~NodeState::kFlagRepair);
    s_.retries_left = cfg_->timing.lock_retries;
    start_attempt(now, out);
    return Reject::none;
  }

  /// Whether a robot in state `s` refuses `m` (no reply, nothing changed) now and in every state it
  /// can reach while `m` waits, crashes included. Hardened only; false whenever unsure. A model
  /// checker may then deliver `m` at once (docs/verification.md, "Inert messages"). The rules follow
  /// receive() and rest on three facts of this class: a robot's attempt never goes back (a LOCK is
  /// taken only above it, an own attempt is numbered above it, a restart resumes the durable
  /// promise); seq >= attempt.seq; and an attempt's phases only move forward (locking, swapping,
  /// committing or rolling back, idle), with acks only growing within one phase.
  static bool ignores_forever(const TeamConfig& cfg, const NodeState& s, const Message& m) {
    if (cfg.variant != Variant::hardened || m.to != s.self) return false;
    if (m.type == MsgType::lock || m.type == MsgType::ack_swap) return false;  // answered: NACK, COMMIT/ABORT
    const Attempt& a = s.attempt;
    if (!a.valid() || a < m.attempt) return false;                       // an attempt it may still join
    if (m.type == MsgType::nack && m.hint_seq > a.seq) return false;     // would raise seq, even after a restart
    if (m.attempt < a) return true;  // an attempt it has left for good: every type left here is refused
    // m is of the robot's current attempt a.
    if (sent_by_initiator(m.type)) {  // SWAP, COMMIT, ABORT to a participant of a
      if (a.initiator == s.self || s.phase != Phase::idle) return false;  // locked, released: still in a
      // Idle after a: never locked by a again. An applied outcome is acknowledged again when asked.
      const bool applied = (s.flags & NodeState::kFlagOutcomeApplied) != 0;
      if (m.type == MsgType::swap) return true;
      if (m.type == MsgType::commit) return !applied;
      return !applied || m.detail == 0;
    }
    // A reply to the initiator of a (ACKLOCK, NACK, ACKCOMMIT, ACKABORT).
    if (a.initiator != s.self) return false;
    const bool counted = (s.acks & (1u << m.from)) != 0;
    switch (s.phase) {
      case Phase::idle:
      case Phase::backoff: return true;  // a is over: its next attempt is a new one
      case Phase::locking: return m.type == MsgType::ack_lock && counted;
      case Phase::swapping: return m.type == MsgType::ack_lock || m.type == MsgType::nack;
      case Phase::committing: return m.type != MsgType::ack_commit || counted;
      case Phase::rolling_back: return m.type != MsgType::ack_abort || counted;
      default: return false;
    }
  }

  // ---- observers --------------------------------------------------------------------------------

  RobotId self() const { return s_.self; }
  RoleId role() const { return s_.role; }
  Phase phase() const { return s_.phase; }
  TimeUs deadline() const { return s_.deadline; }
  const Attempt& attempt() const { return s_.attempt; }
  std::uint16_t incarnation() const { return s_.incarnation; }
  const NodeState& state() const { return s_; }
  const TeamConfig& config() const { return *cfg_; }
  /// True while this robot takes part in someone's attempt as a participant.
  bool locked() const { return s_.phase == Phase::locked || s_.phase == Phase::released; }
  Durable durable() const {
    return Durable{s_.incarnation, s_.attempt, s_.last_decided,
                   (s_.flags & NodeState::kFlagLastCommitted) != 0};
  }
  std::uint64_t hash() const { return s_.hash(); }
  friend bool operator==(const Node& a, const Node& b) { return a.cfg_ == b.cfg_ && a.s_ == b.s_; }
  friend bool operator!=(const Node& a, const Node& b) { return !(a == b); }

 private:
  bool hardened() const { return cfg_->variant == Variant::hardened; }
  std::uint16_t all_acks() const { return static_cast<std::uint16_t>((1u << cfg_->robots) - 1u); }
  std::uint16_t bit(RobotId r) const { return static_cast<std::uint16_t>(1u << r); }

  // The paper identifies an attempt by (sender, sequence number) alone; the hardened variant also by
  // the initiator's incarnation, so that a restarted robot's attempts never alias its earlier ones.
  bool same_attempt(const Attempt& a, const Attempt& b) const {
    if (hardened()) return a == b;
    return a.seq == b.seq && a.initiator == b.initiator;
  }

  // Lamport update. A jump of 2^24 attempts or more is not believed: it can only be forged, and
  // believing it would let one forged message push the counter to wrap-around.
  static constexpr std::uint32_t kMaxSeqJump = 1u << 24;
  void bump_seq(std::uint32_t seen) {
    if (seen > s_.seq && seen - s_.seq < kMaxSeqJump) s_.seq = seen;
  }
  // The highest attempt number this robot has heard of or promised: its own next attempt must be
  // numbered above it, or its promise would go backwards.
  // (The paper's robots number their attempts from their own counter alone.)
  std::uint32_t highest_seq() const {
    return hardened() && s_.attempt.seq > s_.seq ? s_.attempt.seq : s_.seq;
  }

  Reject check_header(const Message& m) const {
    const TeamConfig& c = *cfg_;
    if (m.team != c.team_id) return Reject::wrong_team;
    if (m.from >= c.robots || m.to >= c.robots || m.attempt.initiator >= c.robots) return Reject::unknown_robot;
    if (m.to != s_.self) return Reject::not_for_me;
    if (m.from == s_.self) return Reject::from_self;
    const auto type = static_cast<std::uint8_t>(m.type);
    if (type < 1 || type >= kMsgTypeCount) return Reject::bad_type;
    if (!hardened() && (m.type == MsgType::nack || m.type == MsgType::commit ||
                        m.type == MsgType::ack_commit || m.type == MsgType::ack_abort))
      return Reject::bad_type;
    // Initiator messages come from the attempt's initiator; replies go to it.
    if (sent_by_initiator(m.type) ? m.attempt.initiator != m.from : m.attempt.initiator != m.to)
      return Reject::inconsistent;
    if (m.role != kNoRole && m.role >= c.roles) return Reject::role_out_of_range;
    return Reject::none;
  }

  // ---- participant side ----------------------------------------------------------------------------

  void on_initiator_message(const Message& m, TimeUs now, Output& out) {
    switch (m.type) {
      case MsgType::lock: return on_lock(m, now, out);
      case MsgType::swap: return on_swap(m, now, out);
      case MsgType::commit:
      case MsgType::abort: return on_outcome(m, now, out);
      default: return reject(out, m, Reject::bad_type);
    }
  }

  void on_lock(const Message& m, TimeUs now, Output& out) {
    const bool joined = locked() && same_attempt(m.attempt, s_.attempt);
    if (joined) {
      if (s_.phase == Phase::locked) return reply(out, MsgType::ack_lock, m.from, m.attempt);  // duplicate LOCK
      return reject(out, m, Reject::duplicate);
    }
    // Hardened: a newer attempt of the initiator that locked us replaces its older one, as long as we
    // have let go of nothing (the initiator has abandoned the older one, or it would not start another;
    // and this is what our lock timer would allow a moment later anyway). Under loss this is what lets
    // a retry get through instead of finding its teammates still locked by the lost try.
    const bool superseded = hardened() && s_.phase == Phase::locked && m.attempt.initiator == s_.attempt.initiator &&
                            s_.attempt < m.attempt;
    if (s_.phase != Phase::idle && s_.phase != Phase::backoff && !superseded) {
      if (hardened()) reply(out, MsgType::nack, m.from, m.attempt, static_cast<std::uint8_t>(NackReason::busy));
      return reject(out, m, Reject::busy);
    }
    // Hardened: an attempt must be above every attempt this robot has accepted, so that a delayed or
    // replayed LOCK of an attempt it has already left can never lock it again.
    if (hardened() && s_.attempt.valid() && !(s_.attempt < m.attempt)) {
      reply(out, MsgType::nack, m.from, m.attempt, static_cast<std::uint8_t>(NackReason::stale));
      return reject(out, m, Reject::stale_attempt);
    }
    // ... and not implausibly far above everything heard so far (the same bound as bump_seq).
    if (hardened() && m.attempt.seq - highest_seq() >= kMaxSeqJump && m.attempt.seq > highest_seq())
      return reject(out, m, Reject::inconsistent);
    if (s_.phase == Phase::backoff) emit_abort(out, AbortCause::preempted, false);
    if (superseded) event(out, EventKind::unlocked, UnlockCause::aborted);
    s_.attempt = m.attempt;
    s_.role_before = s_.role;
    s_.phase = Phase::locked;
    s_.flags &= static_cast<std::uint8_t>(~NodeState::kFlagOutcomeApplied);
    s_.deadline = now + cfg_->timing.lock_timeout_us;
    if (hardened()) out.persist = true;
    event(out, EventKind::locked);
    reply(out, MsgType::ack_lock, m.from, m.attempt);
  }

  void on_swap(const Message& m, TimeUs now, Output& out) {
    if (!locked()) return reject(out, m, stale_or(m, Reject::not_locked));
    if (!same_attempt(m.attempt, s_.attempt)) return reject(out, m, stale_or(m, Reject::other_attempt));
    if (check_assignment(*cfg_, m.plan) != AssignmentError::ok) return reject(out, m, Reject::invalid_plan);
    if (hardened()) {
      if (s_.phase == Phase::released) {
        if (m.plan != s_.plan) return reject(out, m, Reject::inconsistent);
        return reply(out, MsgType::ack_swap, m.from, m.attempt);  // duplicate: our ACKSWAP was lost
      }
      // Let go of the old role before anyone may take it; take the new one only on COMMIT.
      s_.plan = m.plan;
      if (m.plan[s_.self] != s_.role) set_role(kNoRole, out);
      s_.phase = Phase::released;
      s_.deadline = now + cfg_->timing.lock_timeout_us;
    } else {
      // The paper: take the new role at once (which is why it cannot keep roles exclusive); for the
      // receiving robot the reassignment is then complete and it unlocks.
      s_.plan = m.plan;
      set_role(m.plan[s_.self], out);
      s_.phase = Phase::idle;
      s_.deadline = kNever;
      s_.flags |= NodeState::kFlagOutcomeApplied;
      event(out, EventKind::unlocked, UnlockCause::completed);
    }
    reply(out, MsgType::ack_swap, m.from, m.attempt);
  }

  void on_outcome(const Message& m, TimeUs now, Output& out) {
    const bool commit = m.type == MsgType::commit;
    const bool same = same_attempt(m.attempt, s_.attempt);
    if (hardened() && s_.phase == Phase::idle && same && (s_.flags & NodeState::kFlagOutcomeApplied)) {
      // Already applied; our acknowledgement was lost. Acknowledge again, change nothing.
      if (commit || m.detail) reply(out, commit ? MsgType::ack_commit : MsgType::ack_abort, m.from, m.attempt);
      return;
    }
    if (!hardened() && !commit && s_.phase == Phase::idle && same && (s_.flags & NodeState::kFlagOutcomeApplied)) {
      // The paper's roll-back reaches a robot that already took its SWAP: back to the previous role.
      s_.flags &= static_cast<std::uint8_t>(~NodeState::kFlagOutcomeApplied);
      set_role(s_.role_before, out);
      return;
    }
    if (!locked()) return reject(out, m, stale_or(m, Reject::not_locked));
    if (!same) return reject(out, m, stale_or(m, Reject::other_attempt));
    if (commit) {
      // Only a robot that has released its old role (and so acknowledged the SWAP) can be told to commit.
      if (s_.phase != Phase::released) return reject(out, m, Reject::wrong_phase);
      set_role(s_.plan[s_.self], out);
    } else {
      set_role(s_.role_before, out);  // roll back, or plain unlock if nothing was swapped yet
    }
    s_.phase = Phase::idle;
    s_.deadline = kNever;
    s_.flags |= NodeState::kFlagOutcomeApplied;
    event(out, EventKind::unlocked, commit ? UnlockCause::completed : UnlockCause::aborted);
    if (hardened() && (commit || m.detail))
      reply(out, commit ? MsgType::ack_commit : MsgType::ack_abort, m.from, m.attempt);
    arm_repair_if_roleless(now);
  }

  // A message of an attempt below this robot's own is stale whatever else is wrong with it.
  Reject stale_or(const Message& m, Reject otherwise) const {
    if (hardened() && s_.attempt.valid() && m.attempt < s_.attempt) return Reject::stale_attempt;
    return otherwise;
  }

  // ---- initiator side -------------------------------------------------------------------------------

  void on_reply(const Message& m, TimeUs now, Output& out) {
    // Hardened: a released robot asks for the outcome by repeating its ACKSWAP. Answer any such
    // question about an attempt of ours that is no longer running: with the recorded decision if it
    // is the last one we decided, else abort (a commit is always recorded, durably, before it is sent).
    if (hardened() && m.type == MsgType::ack_swap &&
        !(is_initiator_phase(s_.phase) && m.attempt == s_.attempt)) {
      const bool committed = m.attempt == s_.last_decided && (s_.flags & NodeState::kFlagLastCommitted);
      Message answer = make(committed ? MsgType::commit : MsgType::abort, m.from, m.attempt);
      answer.detail = 1;  // acknowledgement wanted
      out.messages.push_back(answer);
      return;
    }
    if (!is_initiator_phase(s_.phase) || m.attempt != s_.attempt) {
      if (hardened() && m.type == MsgType::nack) bump_seq(m.hint_seq);
      return reject(out, m, Reject::not_initiator);
    }
    const std::uint16_t b = bit(m.from);
    switch (m.type) {
      case MsgType::ack_lock:
        if (s_.phase != Phase::locking) return reject(out, m, Reject::wrong_phase);
        if (s_.acks & b) return reject(out, m, Reject::duplicate);
        s_.acks |= b;
        if (s_.flags & NodeState::kFlagRepair) s_.plan[m.from] = m.role;  // collect the holdings
        if (s_.acks == all_acks()) enter_swap(now, out);
        return;
      case MsgType::nack:
        bump_seq(m.hint_seq);
        if (s_.phase != Phase::locking) return reject(out, m, Reject::wrong_phase);
        return abort_lock_phase(AbortCause::contention, now, out);
      case MsgType::ack_swap:
        if (hardened() && (s_.phase == Phase::committing || s_.phase == Phase::rolling_back))
          return send(out, s_.phase == Phase::committing ? MsgType::commit : MsgType::abort, m.from, true);
        if (s_.phase != Phase::swapping) return reject(out, m, Reject::wrong_phase);
        if (s_.acks & b) return reject(out, m, Reject::duplicate);
        s_.acks |= b;
        if (s_.acks == all_acks()) {
          if (hardened()) return decide(true, now, out);
          s_.phase = Phase::idle;
          s_.deadline = kNever;
          event(out, EventKind::swap_committed);
        }
        return;
      case MsgType::ack_commit:
      case MsgType::ack_abort: {
        const Phase expected = m.type == MsgType::ack_commit ? Phase::committing : Phase::rolling_back;
        if (s_.phase != expected) return reject(out, m, Reject::wrong_phase);
        if (s_.acks & b) return reject(out, m, Reject::duplicate);
        s_.acks |= b;
        if (s_.acks == all_acks()) settle(true, now, out);
        return;
      }
      default: return reject(out, m, Reject::bad_type);
    }
  }

  void start_attempt(TimeUs now, Output& out) {
    s_.seq = highest_seq() + 1;  // callers refuse when this would wrap
    s_.attempt = Attempt{s_.seq, s_.incarnation, s_.self};
    s_.acks = bit(s_.self);
    s_.resends = 0;
    s_.role_before = s_.role;
    s_.phase = Phase::locking;
    if (s_.flags & NodeState::kFlagRepair) {
      s_.plan = Assignment{};
      s_.plan[s_.self] = s_.role;
    }
    if (hardened()) out.persist = true;
    event(out, EventKind::swap_started);
    broadcast(out, MsgType::lock);
    s_.deadline = now + cfg_->timing.ack_timeout_us;
  }

  void start_repair(TimeUs now, Output& out) {
    if (highest_seq() == UINT32_MAX) return;
    if (cfg_->timing.max_repairs != 0) s_.repairs = static_cast<std::uint8_t>(s_.repairs + 1);
    s_.flags |= NodeState::kFlagRepair;
    s_.retries_left = cfg_->timing.lock_retries;
    start_attempt(now, out);
  }

  // Gives every free role to a robot without one: pinned roles to their pin, the rest in id order.
  bool complete_repair_plan() {
    const TeamConfig& c = *cfg_;
    Assignment& p = s_.plan;
    std::uint32_t held = 0;
    for (std::size_t r = 0; r < c.robots; ++r)
      if (p[r] != kNoRole) held |= 1u << p[r];
    bool changed = false;
    for (RoleId role = 0; role < c.roles; ++role) {
      if (held & (1u << role)) continue;
      const RobotId pin = c.pinned_robot[role];
      RobotId to = kNoRobot;
      if (pin != kNoRobot) {
        if (p[pin] == kNoRole) to = pin;
      } else {
        for (RobotId r = 0; r < c.robots && to == kNoRobot; ++r) {
          if (p[r] != kNoRole) continue;
          // Leave a robot for the free role it is pinned to.
          bool reserved = false;
          for (RoleId other = 0; other < c.roles; ++other)
            if (!(held & (1u << other)) && c.pinned_robot[other] == r) reserved = true;
          if (!reserved) to = r;
        }
      }
      if (to == kNoRobot) continue;
      p[to] = role;
      held |= 1u << role;
      changed = true;
    }
    return changed;
  }

  void enter_swap(TimeUs now, Output& out) {
    if (s_.flags & NodeState::kFlagRepair) {
      AbortCause cause{};
      if (check_assignment(*cfg_, s_.plan, /*require_complete=*/false) != AssignmentError::ok)
        cause = AbortCause::conflicting_holdings;
      else if (!complete_repair_plan())
        cause = AbortCause::nothing_to_do;  // every role is held already
      if (cause != AbortCause{}) {
        broadcast(out, MsgType::abort);
        s_.phase = Phase::idle;
        s_.deadline = kNever;
        emit_abort(out, cause, false);
        return;
      }
    }
    s_.acks = bit(s_.self);
    s_.resends = 0;
    s_.role_before = s_.role;
    if (hardened()) {
      if (s_.plan[s_.self] != s_.role) set_role(kNoRole, out);
    } else {
      set_role(s_.plan[s_.self], out);
    }
    s_.phase = Phase::swapping;
    broadcast(out, MsgType::swap);
    s_.deadline = now + cfg_->timing.ack_timeout_us;
  }

  // Hardened: the one decision of an attempt, recorded durably before anyone hears of it.
  void decide(bool commit, TimeUs now, Output& out) {
    s_.last_decided = s_.attempt;
    if (commit)
      s_.flags |= NodeState::kFlagLastCommitted;
    else
      s_.flags &= static_cast<std::uint8_t>(~NodeState::kFlagLastCommitted);
    out.persist = true;
    set_role(commit ? s_.plan[s_.self] : s_.role_before, out);
    s_.phase = commit ? Phase::committing : Phase::rolling_back;
    s_.acks = bit(s_.self);
    s_.resends = 0;
    event(out, commit ? EventKind::swap_committed : EventKind::swap_rolled_back);
    broadcast(out, commit ? MsgType::commit : MsgType::abort, /*ack_wanted=*/true);
    s_.deadline = now + cfg_->timing.ack_timeout_us;
  }

  void settle(bool complete, TimeUs now, Output& out) {
    s_.phase = Phase::idle;
    s_.deadline = kNever;
    Event e = make_event(EventKind::swap_settled);
    e.retry = complete;
    out.events.push_back(e);
    arm_repair_if_roleless(now);
  }

  void abort_lock_phase(AbortCause cause, TimeUs now, Output& out) {
    broadcast(out, MsgType::abort);  // best effort: a robot that misses it unlocks on its timer
    const bool retry = s_.retries_left > 0;
    emit_abort(out, cause, retry);
    if (retry) {
      s_.retries_left = static_cast<std::uint8_t>(s_.retries_left - 1);
      s_.phase = Phase::backoff;
      const Timing& t = cfg_->timing;
      const auto span = static_cast<std::uint64_t>(t.backoff_max_us - t.backoff_min_us) + 1;
      s_.deadline = now + t.backoff_min_us + static_cast<TimeUs>(Xorshift32::next(s_.rng) % span);
    } else {
      s_.phase = Phase::idle;
      s_.deadline = kNever;
      arm_repair_if_roleless(now);
    }
  }

  void on_timer(TimeUs now, Output& out) {
    const Timing& t = cfg_->timing;
    switch (s_.phase) {
      case Phase::idle:  // hardened: repair of a missing role
        if (hardened() && s_.role == kNoRole) start_repair(now, out);
        return;
      case Phase::backoff:
        if (highest_seq() == UINT32_MAX) {
          s_.phase = Phase::idle;
          return emit_abort(out, AbortCause::exhausted, false);
        }
        return start_attempt(now, out);
      case Phase::locked:
        // No progress: unlock. Safe, because a locked robot has not let go of anything (hardened);
        // the paper's robots also unlock here after taking a SWAP, with whatever role they hold.
        s_.phase = Phase::idle;
        event(out, EventKind::unlocked, UnlockCause::timeout);
        arm_repair_if_roleless(now);
        return;
      case Phase::released:
        // Never fall back to the old role on a timer: someone may hold it. Ask for the outcome again.
        reply(out, MsgType::ack_swap, s_.attempt.initiator, s_.attempt);
        s_.deadline = now + t.lock_timeout_us;
        return;
      case Phase::locking: return abort_lock_phase(AbortCause::lock_timeout, now, out);
      case Phase::swapping:
        if (s_.resends < t.max_resends) return resend(MsgType::swap, now, out);
        if (hardened()) return decide(false, now, out);
        if (cfg_->variant == Variant::paper_rollback) {
          broadcast(out, MsgType::abort);  // everyone back to the role held before
          set_role(s_.role_before, out);
          s_.phase = Phase::idle;
          event(out, EventKind::swap_rolled_back);
          return;
        }
        s_.phase = Phase::idle;  // paper-resend gives up, whatever the silent robots hold
        emit_abort(out, AbortCause::swap_unacked, false);
        return;
      case Phase::committing:
      case Phase::rolling_back:
        if (s_.resends < t.max_resends)
          return resend(s_.phase == Phase::committing ? MsgType::commit : MsgType::abort, now, out);
        return settle(false, now, out);  // released robots that missed it will ask again
    }
  }

  void resend(MsgType type, TimeUs now, Output& out) {
    s_.resends = static_cast<std::uint8_t>(s_.resends + 1);
    for (RobotId r = 0; r < cfg_->robots; ++r)
      if (!(s_.acks & bit(r))) send(out, type, r, type == MsgType::abort);
    s_.deadline = now + cfg_->timing.ack_timeout_us;
  }

  void arm_repair_if_roleless(TimeUs now) {
    const Timing& t = cfg_->timing;
    if (!hardened() || !t.auto_repair || s_.role != kNoRole || s_.phase != Phase::idle) return;
    if (cfg_->roles < cfg_->robots) return;  // with spare robots, being role-less is legitimate
    if (t.max_repairs != 0 && s_.repairs >= t.max_repairs) return;  // gave up: waits for a swap
    const auto jitter = static_cast<TimeUs>(Xorshift32::next(s_.rng) % static_cast<std::uint64_t>(t.repair_delay_us));
    s_.deadline = now + t.repair_delay_us + jitter;
  }

  // ---- outputs --------------------------------------------------------------------------------------

  Message make(MsgType type, RobotId to, const Attempt& attempt) const {
    Message m;
    m.type = type;
    m.from = s_.self;
    m.to = to;
    m.team = cfg_->team_id;
    m.sender_incarnation = s_.incarnation;
    m.attempt = attempt;
    m.role = type == MsgType::ack_lock ? s_.role : kNoRole;
    if (type == MsgType::swap) m.plan = s_.plan;
    return m;
  }
  void send(Output& out, MsgType type, RobotId to, bool ack_wanted = false) {
    Message m = make(type, to, s_.attempt);
    m.detail = ack_wanted ? 1 : 0;
    out.messages.push_back(m);
  }
  void broadcast(Output& out, MsgType type, bool ack_wanted = false) {
    for (RobotId r = 0; r < cfg_->robots; ++r)
      if (r != s_.self) send(out, type, r, ack_wanted);
  }
  void reply(Output& out, MsgType type, RobotId to, const Attempt& attempt, std::uint8_t detail = 0) {
    if (type != MsgType::nack && ROLESWAP_FAULT_POINT(ack_swallowed)) return;
    Message m = make(type, to, attempt);
    m.detail = detail;
    if (type == MsgType::nack) m.hint_seq = s_.attempt.seq > s_.seq ? s_.attempt.seq : s_.seq;
    out.messages.push_back(m);
  }

  void set_role(RoleId role, Output& out) {
    if (role == s_.role) return;
    if (s_.role != kNoRole) {
      Event e = make_event(EventKind::role_released);
      e.role = s_.role;
      out.events.push_back(e);
    }
    s_.role = role;
    if (role != kNoRole) {
      s_.repairs = 0;
      Event e = make_event(EventKind::role_taken);
      e.role = role;
      out.events.push_back(e);
    }
  }

  Event make_event(EventKind kind) const {
    Event e;
    e.kind = kind;
    e.attempt = s_.attempt;
    e.role = s_.role;
    return e;
  }
  template <class Detail>
  void event(Output& out, EventKind kind, Detail detail) {
    Event e = make_event(kind);
    e.detail = static_cast<std::uint8_t>(detail);
    out.events.push_back(e);
  }
  void event(Output& out, EventKind kind) { out.events.push_back(make_event(kind)); }
  void emit_abort(Output& out, AbortCause cause, bool retry) {
    Event e = make_event(EventKind::swap_aborted);
    e.detail = static_cast<std::uint8_t>(cause);
    e.retry = retry;
    out.events.push_back(e);
  }
  void reject(Output& out, const Message& m, Reject why) const {
    Event e = make_event(EventKind::message_rejected);
    e.detail = static_cast<std::uint8_t>(why);
    e.msg = m.type;
    e.peer = m.from;
    e.attempt = m.attempt;
    out.events.push_back(e);
  }

  const TeamConfig* cfg_;
  NodeState s_;
};

}  // namespace roleswap
