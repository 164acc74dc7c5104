// The one definition of what a protocol step does to a team, shared by the exhaustive explorer
// (model::Cluster: abstract time, every interleaving) and the chaos fuzzer (fuzz::Engine: concrete
// time, one seeded schedule). The explorer decides which steps are possible, the fuzzer decides which
// one happens and when; both run this code to decide what it does.
//
//   Action       one step of the explorer's vocabulary (the replay format names steps by these kinds)
//   StepEffects  what a step did: the robot whose code ran, the message, what it emitted, the S3
//                (stale message acted upon) verdict
//   ProtocolStep the node-facing half of a step: deliver a message / fire a timer / initiate a swap /
//                crash-restart a robot, on an array of NodeState and Durable records, at a local time
//                `now` the caller chooses (the explorer: 0 or its quanta; the fuzzer: the robot's
//                skewed clock). Where the emitted messages go (the explorer's in-flight multiset, the
//                fuzzer's fault model) is the caller's: the network is not part of a step's semantics.
#pragma once

#include <cstdint>

#include "roleswap/roleswap.hpp"

namespace roleswap::model {

enum class ActionKind : std::uint8_t { deliver, drop, duplicate, timer, initiate, crash, partition, advance };
inline const char* to_string(ActionKind k) {
  switch (k) {
    case ActionKind::deliver: return "deliver";
    case ActionKind::drop: return "drop";
    case ActionKind::duplicate: return "duplicate";
    case ActionKind::timer: return "timer";
    case ActionKind::initiate: return "initiate";
    case ActionKind::crash: return "crash";
    case ActionKind::partition: return "partition";
    case ActionKind::advance: return "advance";
  }
  return "?";
}

/// One step. `arg` is the index of the message in World::net (deliver/drop/duplicate) or of the
/// proposal (initiate).
struct Action {
  ActionKind kind = ActionKind::deliver;
  RobotId robot = kNoRobot;
  std::uint16_t arg = 0;
  /// The explorer's "wide" variant of a step that starts an attempt just below a Lamport gap of two
  /// (Cluster::for_each_action): the same step, taken from a representative in which that gap is
  /// three or more. Concrete runs (the fuzzer) have no such distinction: there it is the same step.
  bool wide = false;
  /// Protocol steps (deliveries, timers, time passing) are the ones fairness is about; faults and
  /// initiations use up a budget and can never lie on a cycle.
  bool is_protocol_step() const {
    return kind == ActionKind::deliver || kind == ActionKind::timer || kind == ActionKind::advance;
  }
};

/// What a step did, for the property checks and the trace.
struct StepEffects {
  RobotId actor = kNoRobot;  ///< the robot whose code ran (kNoRobot for pure network steps)
  Message message{};         ///< the message delivered, dropped or duplicated
  Output out{};              ///< what the node emitted
  bool stale = false;        ///< S3: the delivered message was stale for its receiver
  bool stale_acted = false;  ///< S3: ... and the receiver acted on it
  std::uint8_t dropped = 0;  ///< messages removed by a drop or partition
  void clear() {
    actor = kNoRobot;
    out.clear();
    stale = stale_acted = false;
    dropped = 0;
  }
};

/// S3: a delivered message is stale if it is not a LOCK and names an attempt other than the
/// receiver's current one, or is a LOCK not above the attempt the receiver last accepted (its
/// promise, for the hardened variant; the attempt it last joined, for the paper's). A stale message
/// may be refused or answered (replies to its sender about its attempt) and may raise the Lamport
/// counter; anything else is acting upon it. Reads eff.out (what the receiver emitted).
inline void judge_staleness(const TeamConfig& cfg, const NodeState& before, const Message& m, const NodeState& after,
                            StepEffects& eff) {
  const bool hardened = cfg.variant == Variant::hardened;
  bool stale = false;
  if (m.type == MsgType::lock) {
    const bool has_accepted = before.attempt.valid() && (hardened || before.attempt.initiator != before.self);
    stale = has_accepted && !(before.attempt < m.attempt) && !(before.attempt == m.attempt);
    // A duplicate LOCK of the attempt the receiver is in is answered again: also only a reply.
    if (before.attempt == m.attempt) stale = true;
  } else {
    stale = !(m.attempt == before.attempt);
  }
  if (!stale) return;
  eff.stale = true;
  NodeState expect = before;
  expect.seq = after.seq;
  bool acted = !(expect == after);
  for (const Event& e : eff.out.events)
    if (e.kind != EventKind::message_rejected) acted = true;
  for (const Message& r : eff.out.messages)
    if (r.to != m.from || !(r.attempt == m.attempt)) acted = true;
  eff.stale_acted = acted;
}

/// The node-facing half of every step that runs protocol code. `node` and `durable` are the team's
/// records indexed by robot; each call runs the real node code (NodeT: Node or a test mutant with
/// Node's interface) for one robot, stores its new state (and its durable record when it asks to
/// persist), and fills `eff` (cleared first). The caller puts eff.out.messages on its network.
template <class NodeT = Node>
struct ProtocolStep {
  /// Delivers `m` to its receiver m.to at the receiver's local time `now`, and judges S3.
  static void deliver(const TeamConfig& cfg, NodeState* node, Durable* durable, const Message& m, TimeUs now,
                      StepEffects& eff) {
    eff.clear();
    eff.message = m;
    const RobotId to = m.to;
    eff.actor = to;
    const NodeState before = node[to];
    NodeT n(cfg, before);
    n.receive(m, now, eff.out);
    node[to] = n.state();
    if (eff.out.persist) durable[to] = n.durable();
    judge_staleness(cfg, before, m, node[to], eff);
  }

  /// Fires robot r's timer at its local time `now` (the node itself decides whether it is due: a
  /// tick before the deadline is a no-op unless a fault point makes the timer fire early).
  static void timer(const TeamConfig& cfg, NodeState* node, Durable* durable, RobotId r, TimeUs now, StepEffects& eff) {
    eff.clear();
    eff.actor = r;
    NodeT n(cfg, node[r]);
    n.tick(now, eff.out);
    node[r] = n.state();
    if (eff.out.persist) durable[r] = n.durable();
  }

  /// Robot r proposes `proposal` at its local time `now`; returns the node's verdict (a refused
  /// proposal changes nothing and emits nothing).
  static Reject initiate(const TeamConfig& cfg, NodeState* node, Durable* durable, RobotId r, const Assignment& proposal,
                         TimeUs now, StepEffects& eff) {
    eff.clear();
    eff.actor = r;
    NodeT n(cfg, node[r]);
    const Reject why = n.initiate(proposal, now, eff.out);
    node[r] = n.state();
    if (eff.out.persist) durable[r] = n.durable();
    return why;
  }

  /// Robot r crashes and restarts at once: volatile state lost, durable record kept, a new
  /// incarnation (persisted by the host at once), a fresh jitter generator from `seed`.
  static void crash(const TeamConfig& cfg, NodeState* node, Durable* durable, RobotId r, std::uint64_t seed, TimeUs now,
                    StepEffects& eff) {
    eff.clear();
    eff.actor = r;
    const NodeT n = NodeT::restarted(cfg, r, durable[r], seed, now);
    node[r] = n.state();
    durable[r] = n.durable();
  }
};

}  // namespace roleswap::model
