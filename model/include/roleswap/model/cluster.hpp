// A cluster: N real protocol nodes plus the network between them, and the one definition of "what
// can happen next" that the exhaustive explorer (roleswap-check) and the fuzzer share.
//
//   World      the global state: every NodeState, every robot's durable record, the fault budgets and
//              the in-flight messages (a multiset; per-link FIFO only when asked for).
//   Action     one step: deliver / drop / duplicate a message, fire a timer, initiate a swap, crash a
//              robot, partition (isolate) a robot, or (bounded timing) let one time quantum pass.
//   Cluster    enumerates the enabled actions of a World, applies one (running the real node code),
//              and maps a World to its canonical abstraction (timing model, Lamport renaming,
//              optionally role symmetry) and to a canonical byte string (the state's identity).
//
// Cluster is templated on the node type so that test-only mutants of the core plug in unchanged; a
// node type needs Node's constructor from (config, NodeState), Node::restarted, receive, tick,
// initiate, state() and durable().
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "roleswap/roleswap.hpp"

namespace roleswap::model {

inline constexpr std::size_t kMaxInFlight = 48;

/// How timers relate to each other and to messages (see docs/verification.md for soundness).
enum class TimingModel : std::uint8_t {
  async = 0,           ///< any armed timer may fire at any moment; messages take any time
  ordered_timers = 1,  ///< as async, but a timer whose longest duration is <= another's shortest, set earlier, fires first
  bounded = 2,         ///< discrete time: quanta pass, a message is delivered or lost within max_delay quanta
};
inline const char* to_string(TimingModel t) {
  switch (t) {
    case TimingModel::async: return "async";
    case TimingModel::ordered_timers: return "ordered-timers";
    case TimingModel::bounded: return "bounded";
  }
  return "?";
}

/// What the environment may do, and how much of it.
struct Bounds {
  std::uint32_t initiators = 0xFFFF;  ///< bit per robot allowed to initiate swaps
  std::uint8_t attempts = 1;          ///< swaps each initiator may start (retries and repairs are the protocol's own)
  std::uint8_t drops = 0;             ///< messages the network may lose
  std::uint8_t dups = 0;              ///< messages the network may duplicate
  std::uint8_t crashes = 0;           ///< crash-restarts (volatile state lost, durable kept)
  std::uint8_t partitions = 0;        ///< isolations: every message to or from one robot lost at once
  bool fifo = false;                  ///< per-link FIFO delivery
  TimingModel timing = TimingModel::async;
  std::uint8_t channel_capacity = 4;  ///< messages in flight per directed link; a step that would exceed it waits
  // bounded timing only:
  TimeUs quantum_us = 50'000;         ///< one tick of discrete time
  std::uint8_t max_delay = 1;         ///< quanta a message may spend in flight
  std::uint8_t drift = 0;             ///< quanta a robot's clock may run ahead (a timer may fire that early)
};

/// Everything that defines a cluster to explore.
struct ClusterSpec {
  TeamConfig team{};
  Bounds bounds{};
  /// The proposals an initiator may make. Empty: every valid complete assignment (pins respected).
  std::vector<Assignment> proposals{};
  bool symmetry = false;  ///< canonicalise up to permutations of interchangeable (unpinned) roles
};

struct InFlight {
  Message msg{};
  std::uint8_t count = 1;  ///< identical copies (made by the duplication fault)
  std::uint8_t age = 0;    ///< bounded timing: quanta spent in flight
};

/// The global state. Only the first `robots` node slots and `nmsg` messages are meaningful.
struct World {
  std::uint8_t robots = 0;
  std::uint8_t drops_left = 0, dups_left = 0, crashes_left = 0, partitions_left = 0;
  std::uint8_t nmsg = 0;
  std::array<std::uint8_t, kMaxRobots> attempts_left{};
  /// ordered-timers: the order in which armed timers were set (1 = earliest, 0 = unarmed).
  std::array<std::uint8_t, kMaxRobots> timer_rank{};
  std::array<NodeState, kMaxRobots> node{};
  std::array<Durable, kMaxRobots> durable{};
  std::array<InFlight, kMaxInFlight> net{};

  /// Copies only the meaningful prefix (a World is mostly spare capacity).
  void assign(const World& o) {
    robots = o.robots;
    drops_left = o.drops_left;
    dups_left = o.dups_left;
    crashes_left = o.crashes_left;
    partitions_left = o.partitions_left;
    nmsg = o.nmsg;
    attempts_left = o.attempts_left;
    timer_rank = o.timer_rank;
    std::copy_n(o.node.begin(), robots, node.begin());
    std::copy_n(o.durable.begin(), robots, durable.begin());
    std::copy_n(o.net.begin(), nmsg, net.begin());
  }
  Assignment holdings() const {
    Assignment a;
    for (RobotId r = 0; r < robots; ++r) a[r] = node[r].role;
    return a;
  }
  std::size_t in_flight() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < nmsg; ++i) n += net[i].count;
    return n;
  }
};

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

enum class StepStatus : std::uint8_t { ok, blocked };

/// Checks that a spec is usable; returns an error message or empty.
inline std::string check_spec(const ClusterSpec& s) {
  if (const char* e = check_config(s.team)) return e;
  if (s.team.robots > 15) return "the explorer handles at most 15 robots";
  const std::uint32_t team_mask = (1u << s.team.robots) - 1u;
  if ((s.bounds.initiators & team_mask) == 0 && s.bounds.attempts > 0) return "no initiator inside the team";
  if (s.bounds.channel_capacity < 1) return "channel capacity must be at least 1";
  if (s.bounds.timing == TimingModel::bounded) {
    if (s.bounds.quantum_us <= 0) return "the time quantum must be positive";
    if (s.bounds.max_delay < 1) return "max delay must be at least one quantum";
  }
  for (const Assignment& a : s.proposals)
    if (check_assignment(s.team, a) != AssignmentError::ok) return "a proposal is not a valid complete assignment";
  return {};
}

/// Every valid complete assignment of the team (pins respected), in lexicographic order.
inline std::vector<Assignment> all_assignments(const TeamConfig& cfg) {
  std::vector<Assignment> out;
  std::vector<int> slot(cfg.robots, -1);  // role of each robot, -1 none
  Assignment a;
  // Place role by role on a free robot.
  auto place = [&](auto&& self, RoleId role) -> void {
    if (role == cfg.roles) {
      out.push_back(a);
      return;
    }
    for (RobotId r = 0; r < cfg.robots; ++r) {
      if (a[r] != kNoRole) continue;
      if (cfg.pinned_robot[role] != kNoRobot && cfg.pinned_robot[role] != r) continue;
      a[r] = role;
      self(self, static_cast<RoleId>(role + 1));
      a[r] = kNoRole;
    }
  };
  place(place, 0);
  std::sort(out.begin(), out.end(), [](const Assignment& x, const Assignment& y) { return x.role_of < y.role_of; });
  return out;
}

template <class NodeT = Node>
class Cluster {
 public:
  using node_type = NodeT;

  explicit Cluster(ClusterSpec spec) : spec_(std::move(spec)) {
    const std::string err = check_spec(spec_);
    if (!err.empty()) throw std::invalid_argument(err);
    if (spec_.proposals.empty()) spec_.proposals = all_assignments(spec_.team);
    n_ = spec_.team.robots;
    if (spec_.symmetry) build_symmetry_group();
    node_bytes_ = 1 + 3 + 3 + 1 + 4 + 1 + 2 + 6 + n_;
    msg_bytes_ = 12 + n_;
  }

  const ClusterSpec& spec() const { return spec_; }
  const TeamConfig& team() const { return spec_.team; }
  const Bounds& bounds() const { return spec_.bounds; }
  std::uint8_t robots() const { return n_; }
  const std::vector<Assignment>& proposals() const { return spec_.proposals; }
  std::size_t symmetry_group_size() const { return perms_.empty() ? 1 : perms_.size(); }
  /// Largest encoding of any World of this cluster.
  std::size_t max_encoded_size() const { return header_bytes() + n_ * (node_bytes_ + 8) + kMaxInFlight * msg_bytes_; }

  /// The team at start: every robot holding its initial role, nothing in flight.
  World initial() const {
    World w;
    w.robots = n_;
    const Bounds& b = spec_.bounds;
    w.drops_left = b.drops;
    w.dups_left = b.dups;
    w.crashes_left = b.crashes;
    w.partitions_left = b.partitions;
    for (RobotId r = 0; r < n_; ++r) {
      const NodeT node(spec_.team, r, seed_for(r, 0));
      w.node[r] = node.state();
      w.durable[r] = node.durable();
      w.attempts_left[r] = (b.initiators >> r) & 1u ? b.attempts : 0;
    }
    canonicalise(w);
    return w;
  }

  // ---- what can happen next ---------------------------------------------------------------------

  /// Calls f(Action) for every enabled action, in a fixed order. (A step whose messages would
  /// overflow a link is still listed; apply() reports it blocked.)
  template <class F>
  void for_each_action(const World& w, F&& f) const {
    const Bounds& b = spec_.bounds;
    // Deliveries: any message (FIFO: the oldest on its link).
    for (std::uint16_t i = 0; i < w.nmsg; ++i)
      if (!b.fifo || first_on_link(w, i)) f(Action{ActionKind::deliver, w.net[i].msg.to, i});
    // Timers.
    for (RobotId r = 0; r < n_; ++r)
      if (timer_may_fire(w, r)) f(Action{ActionKind::timer, r, 0});
    if (b.timing == TimingModel::bounded && time_may_pass(w)) f(Action{ActionKind::advance, kNoRobot, 0});
    // Initiations.
    for (RobotId r = 0; r < n_; ++r) {
      if (w.attempts_left[r] == 0 || w.node[r].phase != Phase::idle) continue;
      for (std::uint16_t p = 0; p < spec_.proposals.size(); ++p) f(Action{ActionKind::initiate, r, p});
    }
    // Faults.
    if (w.drops_left > 0)
      for (std::uint16_t i = 0; i < w.nmsg; ++i) f(Action{ActionKind::drop, w.net[i].msg.to, i});
    if (w.dups_left > 0)
      for (std::uint16_t i = 0; i < w.nmsg; ++i) f(Action{ActionKind::duplicate, w.net[i].msg.to, i});
    if (w.crashes_left > 0)
      for (RobotId r = 0; r < n_; ++r) f(Action{ActionKind::crash, r, 0});
    if (w.partitions_left > 0)
      for (RobotId r = 0; r < n_; ++r)
        if (touches(w, r)) f(Action{ActionKind::partition, r, 0});
  }

  /// Applies `a` to `w` in place, running the real node code; `eff` says what happened. The result
  /// is canonicalised. Returns blocked (and leaves `w` unspecified) if a link would overflow.
  StepStatus apply(World& w, const Action& a, StepEffects& eff) const {
    eff.clear();
    switch (a.kind) {
      case ActionKind::deliver: {
        const Message m = w.net[a.arg].msg;
        eff.message = m;
        remove_copy(w, a.arg);
        const RobotId to = m.to;
        eff.actor = to;
        const NodeState before = w.node[to];
        NodeT node(spec_.team, before);
        node.receive(m, now_for_delivery(), eff.out);
        w.node[to] = node.state();
        judge_staleness(before, m, node.state(), eff);
        if (!absorb(w, to, node, eff.out)) return StepStatus::blocked;
        break;
      }
      case ActionKind::drop:
        eff.message = w.net[a.arg].msg;
        remove_copy(w, a.arg);
        w.drops_left = static_cast<std::uint8_t>(w.drops_left - 1);
        eff.dropped = 1;
        break;
      case ActionKind::duplicate:
        eff.message = w.net[a.arg].msg;
        w.net[a.arg].count = static_cast<std::uint8_t>(w.net[a.arg].count + 1);
        w.dups_left = static_cast<std::uint8_t>(w.dups_left - 1);
        if (link_load(w, eff.message.from, eff.message.to) > spec_.bounds.channel_capacity) return StepStatus::blocked;
        break;
      case ActionKind::timer: {
        eff.actor = a.robot;
        NodeT node(spec_.team, w.node[a.robot]);
        node.tick(fire_time(w.node[a.robot]), eff.out);
        w.node[a.robot] = node.state();
        if (!absorb(w, a.robot, node, eff.out)) return StepStatus::blocked;
        break;
      }
      case ActionKind::initiate: {
        eff.actor = a.robot;
        NodeT node(spec_.team, w.node[a.robot]);
        const Reject why = node.initiate(spec_.proposals[a.arg], 0, eff.out);
        (void)why;  // enabled only when idle, and every proposal is valid: always accepted
        w.attempts_left[a.robot] = static_cast<std::uint8_t>(w.attempts_left[a.robot] - 1);
        w.node[a.robot] = node.state();
        if (!absorb(w, a.robot, node, eff.out)) return StepStatus::blocked;
        break;
      }
      case ActionKind::crash: {
        eff.actor = a.robot;
        const NodeT node = NodeT::restarted(spec_.team, a.robot, w.durable[a.robot],
                                            seed_for(a.robot, w.durable[a.robot].incarnation + 1u), 0);
        w.node[a.robot] = node.state();
        w.durable[a.robot] = node.durable();  // the host persists the new incarnation at once
        w.timer_rank[a.robot] = 0;
        note_timer(w, a.robot);
        w.crashes_left = static_cast<std::uint8_t>(w.crashes_left - 1);
        break;
      }
      case ActionKind::partition: {
        std::uint8_t dropped = 0;
        for (std::size_t i = w.nmsg; i-- > 0;)
          if (w.net[i].msg.from == a.robot || w.net[i].msg.to == a.robot) {
            dropped = static_cast<std::uint8_t>(dropped + w.net[i].count);
            erase_at(w, i);
          }
        eff.dropped = dropped;
        w.partitions_left = static_cast<std::uint8_t>(w.partitions_left - 1);
        break;
      }
      case ActionKind::advance: {
        const TimeUs q = spec_.bounds.quantum_us;
        for (RobotId r = 0; r < n_; ++r)
          if (w.node[r].deadline != kNever) w.node[r].deadline -= q;
        for (std::size_t i = 0; i < w.nmsg; ++i) w.net[i].age = static_cast<std::uint8_t>(w.net[i].age + 1);
        break;
      }
    }
    canonicalise(w);
    return StepStatus::ok;
  }

  // ---- abstraction ------------------------------------------------------------------------------

  /// Maps a World to the canonical representative of its abstract state (idempotent).
  void canonicalise(World& w) const {
    const Bounds& b = spec_.bounds;
    for (RobotId r = 0; r < n_; ++r) {
      NodeState& s = w.node[r];
      if (b.timing == TimingModel::bounded) {
        // Relative deadlines, rounded up to whole quanta (discrete time).
        if (s.deadline != kNever) {
          const TimeUs q = b.quantum_us;
          TimeUs quanta = s.deadline <= 0 ? 0 : (s.deadline + q - 1) / q;
          if (quanta > 250) quanta = 250;
          s.deadline = quanta * q;
        }
      } else {
        // Untimed: only whether the timer is armed matters, and the jitter generator only feeds
        // deadline values, so it is abstracted away too.
        if (s.deadline != kNever) s.deadline = 0;
        s.rng = 1;
      }
    }
    if (w.crashes_left == 0)  // durable records are only ever read by a restart
      for (RobotId r = 0; r < n_; ++r) w.durable[r] = Durable{};
    rename_lamport(w);
    if (b.timing == TimingModel::ordered_timers) compact_ranks(w);
    normalise_network(w);
  }

  // ---- encoding ---------------------------------------------------------------------------------

  /// Canonical byte string of a canonical World (its identity in the visited set). With symmetry
  /// on, the least encoding over the role permutations. Returns the length.
  std::size_t encode(const World& w, std::uint8_t* out) const {
    if (perms_.empty()) return encode_plain(w, out);
    std::uint8_t best[kScratch];
    std::uint8_t cand[kScratch];
    std::size_t best_len = encode_plain(w, best);
    World p;
    for (std::size_t k = 1; k < perms_.size(); ++k) {
      p.assign(w);
      permute_roles(p, perms_[k]);
      const std::size_t len = encode_plain(p, cand);
      if (len < best_len || (len == best_len && std::memcmp(cand, best, len) < 0)) {
        std::memcpy(best, cand, len);
        best_len = len;
      }
    }
    std::memcpy(out, best, best_len);
    return best_len;
  }

  /// Rebuilds a World from encode() output.
  void decode(const std::uint8_t* in, World& w) const {
    std::size_t i = 0;
    w.robots = n_;
    for (RobotId r = 0; r < n_; ++r) w.attempts_left[r] = in[i++];
    w.drops_left = in[i++];
    w.dups_left = in[i++];
    w.crashes_left = in[i++];
    w.partitions_left = in[i++];
    w.nmsg = in[i++];
    for (RobotId r = 0; r < n_; ++r) {
      NodeState& s = w.node[r];
      const std::uint8_t code = in[i++];
      w.timer_rank[r] = 0;
      if (code == 0) {
        s.deadline = kNever;
      } else if (spec_.bounds.timing == TimingModel::bounded) {
        s.deadline = static_cast<TimeUs>(code - 1) * spec_.bounds.quantum_us;
      } else {
        s.deadline = 0;
        if (spec_.bounds.timing == TimingModel::ordered_timers) w.timer_rank[r] = code;
      }
      i = get_attempt(in, i, s.attempt);
      i = get_attempt(in, i, s.last_decided);
      s.seq = in[i++];
      if (spec_.bounds.timing == TimingModel::bounded) {
        s.rng = get32(in + i);
        i += 4;
      } else {
        s.rng = 1;
      }
      s.incarnation = in[i++];
      s.acks = static_cast<std::uint16_t>(in[i] | (in[i + 1] << 8));
      i += 2;
      s.self = r;
      s.role = in[i++];
      s.role_before = in[i++];
      s.phase = static_cast<Phase>(in[i++]);
      s.resends = in[i++];
      s.retries_left = in[i++];
      s.flags = in[i++];
      s.reserved = 0;
      s.plan = Assignment{};
      for (RobotId k = 0; k < n_; ++k) s.plan[k] = in[i++];
    }
    if (w.crashes_left > 0) {
      for (RobotId r = 0; r < n_; ++r) {
        Durable& d = w.durable[r];
        d.incarnation = in[i++];
        i = get_attempt(in, i, d.promised);
        i = get_attempt(in, i, d.last_decided);
        d.last_committed = in[i++] != 0;
      }
    } else {
      for (RobotId r = 0; r < n_; ++r) w.durable[r] = Durable{};
    }
    for (std::size_t k = 0; k < w.nmsg; ++k) i = get_message(in, i, w.net[k]);
  }

  /// Encoded size of one message record, and the record itself (used as a fairness label).
  std::size_t message_record(const InFlight& f, std::uint8_t* out, bool with_count) const {
    return put_message(f, out, with_count);
  }

  // ---- observers used by the properties -------------------------------------------------------------

  /// Quiet (S2): nothing in flight and no robot locked or initiating.
  static bool quiet(const World& w) {
    if (w.nmsg != 0) return false;
    for (RobotId r = 0; r < w.robots; ++r) {
      const Phase p = w.node[r].phase;
      if (p != Phase::idle && p != Phase::backoff) return false;
    }
    return true;
  }
  /// A robot waiting to repair: idle, role-less, timer armed (hardened).
  static bool repair_pending(const World& w) {
    for (RobotId r = 0; r < w.robots; ++r)
      if (w.node[r].phase == Phase::idle && w.node[r].role == kNoRole && w.node[r].deadline != kNever) return true;
    return false;
  }

 private:
  static constexpr std::size_t kScratch = 8 + kMaxRobots * (64 + 8) + kMaxInFlight * 32;

  std::size_t header_bytes() const { return n_ + 5u; }

  static std::uint64_t seed_for(RobotId r, unsigned incarnation) {
    return 0x5EED0000ull + (std::uint64_t{incarnation} << 8) + r;
  }

  // Times fed to the node. Untimed models keep every deadline at 0 and feed now = 0, so that a
  // freshly set deadline (now + timeout > 0) is told apart from one left alone. Bounded timing keeps
  // deadlines relative to the present, which is always 0.
  static constexpr TimeUs now_for_delivery() { return 0; }
  TimeUs fire_time(const NodeState& s) const {
    return s.deadline < 0 ? 0 : s.deadline;  // bounded: the robot's clock has reached its deadline
  }

  bool first_on_link(const World& w, std::size_t i) const {
    for (std::size_t j = 0; j < i; ++j)
      if (w.net[j].msg.from == w.net[i].msg.from && w.net[j].msg.to == w.net[i].msg.to) return false;
    return true;
  }
  static bool touches(const World& w, RobotId r) {
    for (std::size_t i = 0; i < w.nmsg; ++i)
      if (w.net[i].msg.from == r || w.net[i].msg.to == r) return true;
    return false;
  }
  static std::size_t link_load(const World& w, RobotId from, RobotId to) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < w.nmsg; ++i)
      if (w.net[i].msg.from == from && w.net[i].msg.to == to) n += w.net[i].count;
    return n;
  }

  // The duration range of the timer a node has armed, from the phase it is in.
  void timer_range(const NodeState& s, TimeUs& lo, TimeUs& hi) const {
    const Timing& t = spec_.team.timing;
    switch (s.phase) {
      case Phase::locking:
      case Phase::swapping:
      case Phase::committing:
      case Phase::rolling_back: lo = hi = t.ack_timeout_us; return;
      case Phase::locked:
      case Phase::released: lo = hi = t.lock_timeout_us; return;
      case Phase::backoff: lo = t.backoff_min_us; hi = t.backoff_max_us; return;
      case Phase::idle: lo = t.repair_delay_us; hi = 2 * t.repair_delay_us; return;
    }
    lo = hi = 0;
  }

  bool timer_may_fire(const World& w, RobotId r) const {
    const NodeState& s = w.node[r];
    if (s.deadline == kNever) return false;
    const Bounds& b = spec_.bounds;
    if (b.timing == TimingModel::bounded) return s.deadline <= static_cast<TimeUs>(b.drift) * b.quantum_us;
    if (b.timing == TimingModel::ordered_timers) {
      TimeUs lo = 0, hi = 0;
      timer_range(s, lo, hi);
      for (RobotId o = 0; o < n_; ++o) {
        if (o == r || w.node[o].deadline == kNever || w.timer_rank[o] >= w.timer_rank[r]) continue;
        TimeUs olo = 0, ohi = 0;
        timer_range(w.node[o], olo, ohi);
        if (ohi <= lo) return false;  // set earlier and surely shorter: it fires first
      }
    }
    return true;
  }

  bool time_may_pass(const World& w) const {
    for (RobotId r = 0; r < n_; ++r)
      if (w.node[r].deadline != kNever && w.node[r].deadline <= 0) return false;  // a due timer fires first
    for (std::size_t i = 0; i < w.nmsg; ++i)
      if (w.net[i].age >= spec_.bounds.max_delay) return false;  // an overdue message is delivered or lost first
    return true;
  }

  static void erase_at(World& w, std::size_t i) {
    for (std::size_t j = i + 1; j < w.nmsg; ++j) w.net[j - 1] = w.net[j];
    w.nmsg = static_cast<std::uint8_t>(w.nmsg - 1);
  }
  static void remove_copy(World& w, std::size_t i) {
    if (w.net[i].count > 1)
      w.net[i].count = static_cast<std::uint8_t>(w.net[i].count - 1);
    else
      erase_at(w, i);
  }

  // ordered-timers: a node whose timer was (re)set goes to the back of the set order.
  void note_timer(World& w, RobotId r) const {
    if (spec_.bounds.timing != TimingModel::ordered_timers) return;
    const NodeState& s = w.node[r];
    if (s.deadline == kNever) {
      w.timer_rank[r] = 0;
    } else if (s.deadline > 0 || w.timer_rank[r] == 0) {
      std::uint8_t top = 0;
      for (RobotId o = 0; o < n_; ++o) top = std::max(top, w.timer_rank[o]);
      w.timer_rank[r] = static_cast<std::uint8_t>(top + 1);
    }
  }

  // After a node step: persist, stamp the timer order, and put the output on the network.
  bool absorb(World& w, RobotId r, const NodeT& node, const Output& out) const {
    if (out.persist) w.durable[r] = node.durable();
    note_timer(w, r);
    for (const Message& m : out.messages) {
      bool merged = false;
      if (!spec_.bounds.fifo) {
        // An identical message already in flight absorbs a re-send: the network carries at most one
        // copy of each distinct message apart from those the duplication fault makes.
        for (std::size_t i = 0; i < w.nmsg; ++i)
          if (w.net[i].age == 0 && w.net[i].msg == m) {
            merged = true;
            break;
          }
      }
      if (merged) continue;
      if (w.nmsg == kMaxInFlight || link_load(w, m.from, m.to) >= spec_.bounds.channel_capacity) return false;
      InFlight& f = w.net[w.nmsg++];
      f.msg = m;
      f.count = 1;
      f.age = 0;
    }
    return true;
  }

  // S3: a delivered message is stale if it is not a LOCK and names an attempt other than the
  // receiver's current one, or is a LOCK not above the attempt the receiver last accepted (its
  // promise, for the hardened variant; the attempt it last joined, for the paper's). A stale message
  // may be refused or answered (replies to its sender about its attempt) and may raise the Lamport
  // counter; anything else is acting upon it.
  void judge_staleness(const NodeState& before, const Message& m, const NodeState& after, StepEffects& eff) const {
    const bool hardened = spec_.team.variant == Variant::hardened;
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

  // Lamport numbers matter only through their order, equality and "+1": renaming them by an
  // order-preserving map that keeps 0 and shrinks every gap of two or more to exactly two preserves
  // every comparison the code makes now and after one increment (one step adds at most one).
  void rename_lamport(World& w) const {
    {
      // Fast path: every value below 64 and no gap of more than two: already canonical.
      std::uint64_t bits = 1, big = 0;
      auto see = [&](std::uint32_t v) {
        big |= v >> 6;
        bits |= std::uint64_t{1} << (v & 63);
      };
      for (RobotId r = 0; r < n_; ++r) {
        see(w.node[r].attempt.seq);
        see(w.node[r].last_decided.seq);
        see(w.node[r].seq);
        see(w.durable[r].promised.seq);
        see(w.durable[r].last_decided.seq);
      }
      for (std::size_t i = 0; i < w.nmsg; ++i) {
        see(w.net[i].msg.attempt.seq);
        see(w.net[i].msg.hint_seq);
      }
      if (big == 0) {
        const int top = 63 - __builtin_clzll(bits);
        const std::uint64_t below = top >= 63 ? ~0ull : (std::uint64_t{1} << (top + 1)) - 1;
        const std::uint64_t holes = ~bits & below;
        if ((holes & (holes >> 1)) == 0) return;  // no two missing values in a row
      }
    }
    std::uint32_t vals[4 * kMaxRobots + 4 * kMaxRobots + 2 * kMaxInFlight + 1];
    std::size_t nv = 0;
    vals[nv++] = 0;
    for (RobotId r = 0; r < n_; ++r) {
      vals[nv++] = w.node[r].attempt.seq;
      vals[nv++] = w.node[r].last_decided.seq;
      vals[nv++] = w.node[r].seq;
      vals[nv++] = w.durable[r].promised.seq;
      vals[nv++] = w.durable[r].last_decided.seq;
    }
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      vals[nv++] = w.net[i].msg.attempt.seq;
      vals[nv++] = w.net[i].msg.hint_seq;
    }
    std::sort(vals, vals + nv);
    nv = static_cast<std::size_t>(std::unique(vals, vals + nv) - vals);
    // Fast path: already canonical (every gap 1 or 2 from 0).
    bool canonical = true;
    for (std::size_t k = 1; k < nv && canonical; ++k) canonical = vals[k] - vals[k - 1] <= 2;
    if (canonical) return;
    std::uint32_t mapped[sizeof(vals) / sizeof(vals[0])];
    mapped[0] = 0;
    for (std::size_t k = 1; k < nv; ++k) mapped[k] = mapped[k - 1] + std::min<std::uint32_t>(vals[k] - vals[k - 1], 2);
    auto map = [&](std::uint32_t& v) {
      const std::size_t k = static_cast<std::size_t>(std::lower_bound(vals, vals + nv, v) - vals);
      v = mapped[k];
    };
    for (RobotId r = 0; r < n_; ++r) {
      map(w.node[r].attempt.seq);
      map(w.node[r].last_decided.seq);
      map(w.node[r].seq);
      map(w.durable[r].promised.seq);
      map(w.durable[r].last_decided.seq);
    }
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      map(w.net[i].msg.attempt.seq);
      map(w.net[i].msg.hint_seq);
    }
  }

  void compact_ranks(World& w) const {
    std::uint8_t order[kMaxRobots];
    std::size_t k = 0;
    for (RobotId r = 0; r < n_; ++r)
      if (w.node[r].deadline == kNever) w.timer_rank[r] = 0;
      else order[k++] = r;
    std::sort(order, order + k, [&](RobotId a, RobotId b) { return w.timer_rank[a] < w.timer_rank[b]; });
    for (std::size_t j = 0; j < k; ++j) w.timer_rank[order[j]] = static_cast<std::uint8_t>(j + 1);
  }

  // Merge identical entries (same message, same age) and put the network in canonical order:
  // sorted by content (FIFO: grouped by link, arrival order kept within a link).
  void normalise_network(World& w) const {
    if (spec_.bounds.fifo) {
      std::stable_sort(w.net.begin(), w.net.begin() + w.nmsg, [](const InFlight& a, const InFlight& b) {
        if (a.msg.from != b.msg.from) return a.msg.from < b.msg.from;
        return a.msg.to < b.msg.to;
      });
      return;
    }
    if (w.nmsg < 2) return;
    std::uint8_t rec[kMaxInFlight][40];
    std::uint8_t idx[kMaxInFlight];
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      put_message(w.net[i], rec[i], false);
      idx[i] = static_cast<std::uint8_t>(i);
    }
    const std::size_t len = msg_bytes_ - 1;
    // Insertion sort: the network is small and usually nearly sorted.
    for (std::size_t i = 1; i < w.nmsg; ++i) {
      const std::uint8_t x = idx[i];
      std::size_t j = i;
      while (j > 0 && std::memcmp(rec[idx[j - 1]], rec[x], len) > 0) {
        idx[j] = idx[j - 1];
        --j;
      }
      idx[j] = x;
    }
    bool ordered = true;
    for (std::size_t i = 0; i < w.nmsg; ++i) ordered = ordered && idx[i] == i;
    bool duplicates = false;
    for (std::size_t i = 1; i < w.nmsg && !duplicates; ++i)
      duplicates = std::memcmp(rec[idx[i]], rec[idx[i - 1]], len) == 0;
    if (ordered && !duplicates) return;
    // Permute (and merge) through raw storage: default-constructing a World-sized array per step costs.
    alignas(InFlight) unsigned char raw[kMaxInFlight * sizeof(InFlight)];
    auto* tmp = reinterpret_cast<InFlight*>(raw);
    std::size_t out = 0;
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      const InFlight& f = w.net[idx[i]];
      if (out > 0 && std::memcmp(rec[idx[i]], rec[idx[i - 1]], len) == 0) {
        tmp[out - 1].count = static_cast<std::uint8_t>(tmp[out - 1].count + f.count);
        continue;
      }
      std::memcpy(static_cast<void*>(&tmp[out++]), &f, sizeof(InFlight));
    }
    std::memcpy(static_cast<void*>(w.net.data()), tmp, out * sizeof(InFlight));
    w.nmsg = static_cast<std::uint8_t>(out);
  }

  // ---- byte encoding ----------------------------------------------------------------------------

  static std::uint8_t lo8(std::uint32_t v) { return static_cast<std::uint8_t>(v); }
  static std::size_t put_attempt(std::uint8_t* out, std::size_t i, const Attempt& a) {
    out[i++] = lo8(a.seq);
    out[i++] = lo8(a.incarnation);
    out[i++] = a.initiator;
    return i;
  }
  static std::size_t get_attempt(const std::uint8_t* in, std::size_t i, Attempt& a) {
    a.seq = in[i++];
    a.incarnation = in[i++];
    a.initiator = in[i++];
    return i;
  }
  static std::uint32_t get32(const std::uint8_t* p) {
    return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[3]} << 24);
  }

  std::size_t put_message(const InFlight& f, std::uint8_t* out, bool with_count) const {
    const Message& m = f.msg;
    std::size_t i = 0;
    out[i++] = static_cast<std::uint8_t>(m.type);
    out[i++] = m.from;
    out[i++] = m.to;
    out[i++] = lo8(m.sender_incarnation);
    i = put_attempt(out, i, m.attempt);
    out[i++] = m.role;
    out[i++] = m.detail;
    out[i++] = lo8(m.hint_seq);
    out[i++] = f.age;
    for (RobotId k = 0; k < n_; ++k) out[i++] = m.plan[k];
    if (with_count) out[i++] = f.count;
    return i;
  }
  std::size_t get_message(const std::uint8_t* in, std::size_t i, InFlight& f) const {
    Message& m = f.msg;
    m = Message{};
    m.type = static_cast<MsgType>(in[i++]);
    m.from = in[i++];
    m.to = in[i++];
    m.sender_incarnation = in[i++];
    i = get_attempt(in, i, m.attempt);
    m.role = in[i++];
    m.detail = in[i++];
    m.hint_seq = in[i++];
    f.age = in[i++];
    for (RobotId k = 0; k < n_; ++k) m.plan[k] = in[i++];
    f.count = in[i++];
    m.team = spec_.team.team_id;
    return i;
  }

  std::size_t encode_plain(const World& w, std::uint8_t* out) const {
    std::size_t i = 0;
    for (RobotId r = 0; r < n_; ++r) out[i++] = w.attempts_left[r];
    out[i++] = w.drops_left;
    out[i++] = w.dups_left;
    out[i++] = w.crashes_left;
    out[i++] = w.partitions_left;
    out[i++] = w.nmsg;
    const bool bounded = spec_.bounds.timing == TimingModel::bounded;
    for (RobotId r = 0; r < n_; ++r) {
      const NodeState& s = w.node[r];
      std::uint8_t code = 0;
      if (s.deadline != kNever) {
        if (bounded) code = static_cast<std::uint8_t>(s.deadline / spec_.bounds.quantum_us + 1);
        else if (spec_.bounds.timing == TimingModel::ordered_timers) code = w.timer_rank[r];
        else code = 1;
      }
      out[i++] = code;
      i = put_attempt(out, i, s.attempt);
      i = put_attempt(out, i, s.last_decided);
      out[i++] = lo8(s.seq);
      if (bounded)
        for (int b = 0; b < 4; ++b) out[i++] = static_cast<std::uint8_t>(s.rng >> (8 * b));
      out[i++] = lo8(s.incarnation);
      out[i++] = static_cast<std::uint8_t>(s.acks);
      out[i++] = static_cast<std::uint8_t>(s.acks >> 8);
      out[i++] = s.role;
      out[i++] = s.role_before;
      out[i++] = static_cast<std::uint8_t>(s.phase);
      out[i++] = s.resends;
      out[i++] = s.retries_left;
      out[i++] = s.flags;
      for (RobotId k = 0; k < n_; ++k) out[i++] = s.plan[k];
    }
    if (w.crashes_left > 0) {
      for (RobotId r = 0; r < n_; ++r) {
        const Durable& d = w.durable[r];
        out[i++] = lo8(d.incarnation);
        i = put_attempt(out, i, d.promised);
        i = put_attempt(out, i, d.last_decided);
        out[i++] = d.last_committed ? 1 : 0;
      }
    }
    if (perms_.empty() || spec_.bounds.fifo) {
      for (std::size_t k = 0; k < w.nmsg; ++k) i += put_message(w.net[k], out + i, true);
    } else {
      // A role permutation reorders the (content-sorted) network: sort the records here.
      std::uint8_t rec[kMaxInFlight][40];
      std::uint8_t idx[kMaxInFlight];
      for (std::size_t k = 0; k < w.nmsg; ++k) {
        put_message(w.net[k], rec[k], true);
        idx[k] = static_cast<std::uint8_t>(k);
      }
      std::sort(idx, idx + w.nmsg, [&](std::uint8_t a, std::uint8_t b) { return std::memcmp(rec[a], rec[b], msg_bytes_) < 0; });
      for (std::size_t k = 0; k < w.nmsg; ++k) {
        std::memcpy(out + i, rec[idx[k]], msg_bytes_);
        i += msg_bytes_;
      }
    }
    return i;
  }

  // ---- symmetry -----------------------------------------------------------------------------------

  // Roles nobody is pinned to are interchangeable: the protocol only compares role ids for equality
  // and the proposal set (every valid assignment) is closed under permuting them. Not so for the
  // hardened repair plan (it hands free roles out in id order), so symmetry is refused when a
  // hardened robot can crash (see Checker).
  void build_symmetry_group() {
    std::vector<RoleId> free;
    for (RoleId role = 0; role < spec_.team.roles; ++role)
      if (spec_.team.pinned_robot[role] == kNoRobot) free.push_back(role);
    std::vector<RoleId> img = free;
    do {
      std::array<RoleId, 256> p{};
      for (std::size_t v = 0; v < 256; ++v) p[v] = static_cast<RoleId>(v);
      for (std::size_t k = 0; k < free.size(); ++k) p[free[k]] = img[k];
      perms_.push_back(p);
    } while (std::next_permutation(img.begin(), img.end()));
    if (perms_.size() <= 1) perms_.clear();
  }
  void permute_roles(World& w, const std::array<RoleId, 256>& p) const {
    for (RobotId r = 0; r < n_; ++r) {
      NodeState& s = w.node[r];
      s.role = p[s.role];
      s.role_before = p[s.role_before];
      for (RobotId k = 0; k < n_; ++k) s.plan[k] = p[s.plan[k]];
    }
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      Message& m = w.net[i].msg;
      m.role = p[m.role];
      for (RobotId k = 0; k < n_; ++k) m.plan[k] = p[m.plan[k]];
    }
  }

  ClusterSpec spec_;
  std::uint8_t n_ = 0;
  std::size_t node_bytes_ = 0;
  std::size_t msg_bytes_ = 0;
  std::vector<std::array<RoleId, 256>> perms_;
};

}  // namespace roleswap::model
