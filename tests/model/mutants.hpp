// Test-only mutants of the protocol core: each wraps the real roleswap::Node and breaks one rule, so
// that the explorer itself is tested (each must be caught, with the expected property and a shortest
// trace). They plug into Cluster<NodeT> through the same interface as Node.
#pragma once

#include "roleswap/roleswap.hpp"

namespace roleswap::mutants {

/// The shared wrapper: forwards to a real Node, with hooks a mutant overrides.
template <class Derived>
class Wrapped {
 public:
  Wrapped(const TeamConfig& cfg, RobotId self, std::uint64_t seed) : cfg_(&cfg), n_(cfg, self, seed) {}
  Wrapped(const TeamConfig& cfg, const NodeState& s) : cfg_(&cfg), n_(cfg, s) {}
  static Derived restarted(const TeamConfig& cfg, RobotId self, const Durable& d, std::uint64_t seed, TimeUs now) {
    return Derived(cfg, Node::restarted(cfg, self, d, seed, now).state());
  }
  void receive(const Message& m, TimeUs now, Output& out) { n_.receive(m, now, out); }
  void tick(TimeUs now, Output& out) { n_.tick(now, out); }
  Reject initiate(const Assignment& p, TimeUs now, Output& out) { return n_.initiate(p, now, out); }
  const NodeState& state() const { return n_.state(); }
  Durable durable() const { return n_.durable(); }

 protected:
  void set(const NodeState& s) { n_ = Node(*cfg_, s); }
  const TeamConfig* cfg_;
  Node n_;
};

/// Ignores sequence numbers: a LOCK is accepted whatever the attempts accepted before, and SWAP,
/// COMMIT and ABORT are taken as the current attempt's.
class IgnoreSequenceNumbers : public Wrapped<IgnoreSequenceNumbers> {
 public:
  using Wrapped::Wrapped;
  void receive(const Message& m, TimeUs now, Output& out) {
    NodeState s = state();
    Message copy = m;
    if (m.type == MsgType::lock && (s.phase == Phase::idle || s.phase == Phase::backoff) && s.attempt.valid()) {
      const Attempt keep = s.attempt;
      s.attempt = Attempt{};
      set(s);
      n_.receive(copy, now, out);
      if (state().phase == Phase::idle || state().phase == Phase::backoff) {  // refused anyway: keep the promise
        NodeState after = state();
        after.attempt = keep;
        set(after);
      }
      return;
    }
    if ((m.type == MsgType::swap || m.type == MsgType::commit || m.type == MsgType::abort) &&
        (s.phase == Phase::locked || s.phase == Phase::released) && m.from == s.attempt.initiator)
      copy.attempt = s.attempt;
    n_.receive(copy, now, out);
  }
};

/// Accepts a second lock: a LOCK of another attempt while locked (or released) is taken as if idle.
class AcceptSecondLock : public Wrapped<AcceptSecondLock> {
 public:
  using Wrapped::Wrapped;
  void receive(const Message& m, TimeUs now, Output& out) {
    NodeState s = state();
    if (m.type == MsgType::lock && (s.phase == Phase::locked || s.phase == Phase::released) && !(m.attempt == s.attempt) &&
        s.attempt < m.attempt) {
      s.phase = Phase::idle;
      set(s);
    }
    n_.receive(m, now, out);
  }
};

/// Reverts on a timer after letting go: a released robot whose timer fires takes its old role back.
class RevertOnTimerAfterRelease : public Wrapped<RevertOnTimerAfterRelease> {
 public:
  using Wrapped::Wrapped;
  void tick(TimeUs now, Output& out) {
    NodeState s = state();
    if (s.phase == Phase::released && s.deadline != kNever && now >= s.deadline) {
      s.role = s.role_before;
      s.phase = Phase::idle;
      s.deadline = kNever;
      set(s);
      return;
    }
    n_.tick(now, out);
  }
};

/// Never gives up a lock: a locked robot whose lock timer fires re-arms it and stays locked, so an
/// initiator that went silent keeps it locked forever (a liveness failure, L1; safety is untouched).
class KeepLockOnTimer : public Wrapped<KeepLockOnTimer> {
 public:
  using Wrapped::Wrapped;
  void tick(TimeUs now, Output& out) {
    NodeState s = state();
    if (s.phase == Phase::locked && s.deadline != kNever && now >= s.deadline) {
      s.deadline = now + cfg_->timing.lock_timeout_us;
      set(s);
      return;
    }
    n_.tick(now, out);
  }
};

/// Skips the roll-back: a released robot told ABORT unlocks without retaking its old role.
class SkipRollback : public Wrapped<SkipRollback> {
 public:
  using Wrapped::Wrapped;
  void receive(const Message& m, TimeUs now, Output& out) {
    const NodeState before = state();
    n_.receive(m, now, out);
    if (m.type == MsgType::abort && before.phase == Phase::released && state().phase == Phase::idle) {
      NodeState s = state();
      s.role = kNoRole;
      set(s);
    }
  }
};

/// Reuses an attempt number after a restart: the restarted robot forgets its durable record and
/// keeps its incarnation, so its new attempts alias those of its earlier life.
class ReuseAttemptAfterRestart : public Wrapped<ReuseAttemptAfterRestart> {
 public:
  using Wrapped::Wrapped;
  static ReuseAttemptAfterRestart restarted(const TeamConfig& cfg, RobotId self, const Durable& d, std::uint64_t seed,
                                            TimeUs now) {
    NodeState s = Node::restarted(cfg, self, Durable{}, seed, now).state();
    s.incarnation = d.incarnation;
    s.attempt = Attempt{};
    s.last_decided = Attempt{};
    s.seq = 0;
    return ReuseAttemptAfterRestart(cfg, s);
  }
  Durable durable() const {
    Durable d = n_.durable();
    return d;
  }
};

}  // namespace roleswap::mutants
