// A cluster: N real protocol nodes plus the network between them, and the explorer's definition of
// "what can happen next" (which steps are enabled). What a step does to the robots is step.hpp's
// ProtocolStep, which the chaos fuzzer runs too (fuzz/engine.hpp): the explorer decides which steps
// are possible, the fuzzer decides which one happens and when, both run the same step code.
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
#include <type_traits>
#include <utility>
#include <vector>

#include "roleswap/model/step.hpp"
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
  /// An identical message already in flight absorbs a re-send (the explorer's bound). Off: the re-send
  /// is a second copy (the real network's behaviour). Off is for re-executing concrete runs with
  /// Cluster::step (tests/fuzz/differential_test.cpp); the explorer's encoding assumes it on.
  bool absorb_resends = true;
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
  /// Rename Lamport numbers (see rename_lamport). Off only to check the renaming against the
  /// concrete numbers (tests/model): without it retry and repair loops are infinite chains.
  bool lamport_renaming = true;
  /// Explore the wide variant of a step that starts an attempt below a Lamport gap of two (see
  /// for_each_action): what makes the renaming provably sound. Off only in tests/model, which
  /// compare the renamed space with and without them against the concrete one.
  bool lamport_wide_steps = true;
  /// Remove every in-flight message that its receiver ignores forever (NodeT::ignores_forever): as if
  /// delivered at once, which changes nothing. A safety-only reduction under async timing, sound for
  /// S1, S2, S3 and deadlock (docs/verification.md, "Inert messages"); traces show those deliveries.
  bool collect_inert = false;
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
    // Element loops, not memmove calls: the copies are short and this runs once per transition.
    for (std::size_t i = 0; i < robots; ++i) node[i] = o.node[i];
    for (std::size_t i = 0; i < robots; ++i) durable[i] = o.durable[i];
    for (std::size_t i = 0; i < nmsg; ++i) net[i] = o.net[i];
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

enum class StepStatus : std::uint8_t { ok, blocked };

/// Whether a node type states which messages it ignores forever (Node does; the test mutants do not).
template <class NodeT, class = void>
struct has_ignores_forever : std::false_type {};
template <class NodeT>
struct has_ignores_forever<NodeT, std::void_t<decltype(NodeT::ignores_forever(std::declval<const TeamConfig&>(),
                                                                               std::declval<const NodeState&>(),
                                                                               std::declval<const Message&>()))>>
    : std::true_type {};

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
  if (s.collect_inert && s.team.variant != Variant::hardened)
    return "collecting inert messages needs the hardened variant (the paper's robots have no such rules)";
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
  /// Record sizes (words) the layout may use, and the new messages one step may send on the fast path.
  static constexpr std::size_t kMaxNodeWords = 5, kMaxMsgWords = 2, kMaxHeaderWords = 2, kMaxDurableWords = 1,
                               kMaxFresh = 16;
  using Steps = ProtocolStep<NodeT>;  ///< what a step does to the robots (step.hpp, shared with the fuzzer)

  explicit Cluster(ClusterSpec spec) : spec_(std::move(spec)) {
    const std::string err = check_spec(spec_);
    if (!err.empty()) throw std::invalid_argument(err);
    if (spec_.collect_inert && !has_ignores_forever<NodeT>::value)
      throw std::invalid_argument("this node type does not say which messages it ignores forever (collect_inert)");
    if (spec_.proposals.empty()) spec_.proposals = all_assignments(spec_.team);
    n_ = spec_.team.robots;
    if (spec_.symmetry) build_symmetry_group();
    build_layout();
    delta_ok_ = perms_.empty() && spec_.bounds.timing != TimingModel::ordered_timers;
  }

  const ClusterSpec& spec() const { return spec_; }
  const TeamConfig& team() const { return spec_.team; }
  const Bounds& bounds() const { return spec_.bounds; }
  std::uint8_t robots() const { return n_; }
  const std::vector<Assignment>& proposals() const { return spec_.proposals; }
  std::size_t symmetry_group_size() const { return perms_.empty() ? 1 : perms_.size(); }
  /// Largest encoding of any World of this cluster.
  std::size_t max_encoded_size() const {
    return 8 * (lay_.header_words + n_ * (lay_.node_words + lay_.durable_words) + kMaxInFlight * lay_.msg_words);
  }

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
    // Deliveries: any message (FIFO: the oldest on its link, the first of its link in w.net).
    if (b.fifo) {
      std::uint64_t seen[kMaxRobots * kMaxRobots / 64] = {};
      for (std::uint16_t i = 0; i < w.nmsg; ++i) {
        const std::size_t link = std::size_t{w.net[i].msg.from} * kMaxRobots + w.net[i].msg.to;
        const std::uint64_t bit = std::uint64_t{1} << (link & 63);
        if (link < kMaxRobots * kMaxRobots && (seen[link >> 6] & bit)) continue;
        if (link < kMaxRobots * kMaxRobots) seen[link >> 6] |= bit;
        f(Action{ActionKind::deliver, w.net[i].msg.to, i});
      }
    } else {
      for (std::uint16_t i = 0; i < w.nmsg; ++i) f(Action{ActionKind::deliver, w.net[i].msg.to, i});
    }
    // A step that starts an attempt takes the new Lamport value x = (the robot's highest) + 1. If x is
    // missing and x + 1 present, the renamed gap of two below x + 1 stands for every concrete gap of
    // two or more, and the successor differs: x + 1 right above x (the gap was two) or a gap of two
    // above x (it was three or more). Such a step is listed twice, the second time `wide` (see step()).
    LamportGaps gaps;
    // Timers.
    for (RobotId r = 0; r < n_; ++r)
      if (timer_may_fire(w, r)) {
        f(Action{ActionKind::timer, r, 0});
        if (timer_starts_attempt(w.node[r]) && gaps.below_gap_of_two(*this, w, r))
          f(Action{ActionKind::timer, r, 0, true});
      }
    if (b.timing == TimingModel::bounded && time_may_pass(w)) f(Action{ActionKind::advance, kNoRobot, 0});
    // Initiations.
    for (RobotId r = 0; r < n_; ++r) {
      if (w.attempts_left[r] == 0 || w.node[r].phase != Phase::idle) continue;
      const bool wide = gaps.below_gap_of_two(*this, w, r);
      for (std::uint16_t p = 0; p < spec_.proposals.size(); ++p) {
        f(Action{ActionKind::initiate, r, p});
        if (wide) f(Action{ActionKind::initiate, r, p, true});
      }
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
    if (step(w, a, eff) == StepStatus::blocked) return StepStatus::blocked;
    canonicalise(w);
    return StepStatus::ok;
  }
  /// apply() without collecting inert messages: traces deliver them one by one (Checker::replay).
  StepStatus apply_keeping_inert(World& w, const Action& a, StepEffects& eff) const {
    if (step(w, a, eff) == StepStatus::blocked) return StepStatus::blocked;
    canonical_values(w);
    normalise_network(w);
    return StepStatus::ok;
  }

  /// The index of an in-flight message its receiver ignores forever, or -1 (none, or collect_inert off).
  int first_inert(const World& w) const {
    if (spec_.collect_inert)
      for (std::size_t i = 0; i < w.nmsg; ++i)
        if (inert(w, i)) return static_cast<int>(i);
    return -1;
  }
  /// ClusterSpec::collect_inert: removes every in-flight message its receiver ignores forever (all of
  /// its copies), keeping the others' order. Returns whether it removed any.
  bool collect_inert(World& w) const {
    if (!spec_.collect_inert) return false;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      if (inert(w, i)) continue;
      if (kept != i) w.net[kept] = w.net[i];
      ++kept;
    }
    const bool removed = kept != w.nmsg;
    w.nmsg = static_cast<std::uint8_t>(kept);
    return removed;
  }

  /// The explorer's fast path: `w` is a copy of `parent`, a World decoded from the canonical encoding
  /// `parent_rec`. Applies `a` to `w` like apply() and writes the successor's canonical encoding to
  /// `out` (length in `len`), the same bytes as apply() followed by encode(). The successor is
  /// canonical except for the order of its network (which the encoding has), so use `w` only for
  /// order-independent questions (roles, phases, quietness) and the encoding for everything else.
  StepStatus apply_encoded(const World& parent, const std::uint8_t* parent_rec, World& w, const Action& a,
                           StepEffects& eff, std::uint8_t* out, std::size_t& len) const {
    RecordHashes ph;
    hash_record(parent_rec, ph);
    Delta d;
    bool built = false;
    std::uint64_t fp = 0;
    if (apply_fingerprinted(parent, ph, w, a, eff, d, out, len, built, fp) == StepStatus::blocked)
      return StepStatus::blocked;
    if (!built) len = assemble(parent_rec, d, out);
    return StepStatus::ok;
  }

  // ---- fingerprints -------------------------------------------------------------------------------

  /// A state's fingerprint is the sum (mod 2^64) of a 64-bit hash of each component of its canonical
  /// record: the header, each robot's node record and durable record (hashed with the robot's slot),
  /// each in-flight message record (with its count; under --fifo also with its position on its link).
  /// It is a function of the canonical state alone, and a step that changes one robot and a few
  /// messages changes it by swapping a few component hashes, so the explorer fingerprints a successor
  /// without building its record (apply_fingerprinted), and builds the record only for a new state.
  /// The components of a record form a set (equal messages are merged into one record with a count;
  /// FIFO copies differ by position), so two different states differ in some component, whose hash
  /// enters one sum and not the other: with hashes that behave as independent uniform values the
  /// sums collide with probability 2^-64 per pair, the assumption behind TLC's collision estimate.
  std::uint64_t fingerprint(const std::uint8_t* rec) const {
    RecordHashes h;
    hash_record(rec, h);
    return h.total;
  }

  /// The component hashes of a record (see fingerprint()), kept per expanded state.
  struct RecordHashes {
    std::uint64_t total = 0, header = 0;
    std::uint64_t node[kMaxRobots], durable[kMaxRobots], msg[kMaxInFlight];
    std::uint64_t msg_base[kMaxInFlight];           ///< message_hash() of each message (msg[] at position 0)
    std::uint64_t key[kMaxInFlight][kMaxMsgWords];  ///< the message records
    std::uint8_t pos[kMaxInFlight];                 ///< FIFO: a message's position on its link
    std::uint8_t link[kMaxInFlight];                ///< a message's link (from * robots + to)
    std::uint8_t on_link[kMaxRobots * kMaxRobots];  ///< FIFO: messages per link (from * robots + to)
    std::size_t msg_at = 0;                         ///< word offset of the first message record
  };
  void hash_record(const std::uint8_t* rec, RecordHashes& h) const {
    const Layout& L = lay_;
    std::uint8_t crashes = 0, nmsg = 0;
    header_counts(rec, crashes, nmsg);
    std::size_t at = L.header_words;
    h.header = component_hash(rec, L.header_words, kTagHeader);
    std::uint64_t total = h.header;
    for (RobotId r = 0; r < n_; ++r, at += L.node_words) {
      h.node[r] = component_hash(rec + 8 * at, L.node_words, kTagNode + r);
      total += h.node[r];
    }
    if (crashes > 0)
      for (RobotId r = 0; r < n_; ++r, at += L.durable_words) {
        h.durable[r] = component_hash(rec + 8 * at, L.durable_words, kTagDurable + r);
        total += h.durable[r];
      }
    h.msg_at = at;
    const bool fifo = spec_.bounds.fifo;
    if (fifo) std::memset(h.on_link, 0, std::size_t{n_} * n_);
    for (std::size_t j = 0; j < nmsg; ++j, at += L.msg_words) {
      std::uint64_t* key = h.key[j];
      key[1] = 0;
      copy_words<kMaxMsgWords>(key, rec + 8 * at, L.msg_words);
      h.link[j] = static_cast<std::uint8_t>(link_of(key));
      h.msg_base[j] = h.msg[j] = message_hash(key);
      if (fifo) {
        h.pos[j] = h.on_link[h.link[j]]++;
        h.msg[j] = at_position(h.msg_base[j], h.pos[j]);
      }
      total += h.msg[j];
    }
    h.total = total;
  }

  /// The words of a successor's record that differ from its parent's (see prepare_delta).
  struct Delta {
    std::uint64_t header[kMaxHeaderWords], node[kMaxNodeWords], durable[kMaxDurableWords];
    std::uint64_t changed[kMaxMsgWords];           ///< the acted-on message, its count changed
    std::uint64_t fresh[kMaxFresh][kMaxMsgWords];  ///< the new messages, in record order
    RobotId actor = kNoRobot;
    bool on_message = false, removed = false, durable_too = false;
    std::uint16_t arg = 0;
    std::uint8_t nfresh = 0, nmsg = 0, parent_nmsg = 0;
    std::uint64_t gone = 0;  ///< collect_inert: parent messages (by index, not the acted-on one) left out
  };

  /// apply_encoded() without building the record where it can: gives the successor's fingerprint and
  /// either its record in `out` (`built`; `len` its length) or the delta from the parent's record in
  /// `d` (`len` the length of the record assemble() will write).
  StepStatus apply_fingerprinted(const World& parent, const RecordHashes& ph, World& w,
                                 const Action& a, StepEffects& eff, Delta& d, std::uint8_t* out, std::size_t& len,
                                 bool& built, std::uint64_t& fp) const {
    if (step(w, a, eff) == StepStatus::blocked) return StepStatus::blocked;
    bool full = collect_inert(w) || !delta_ok_ || a.kind == ActionKind::crash || a.kind == ActionKind::partition ||
                a.kind == ActionKind::advance || a.wide;  // wide: every value above the new one moved
    if (full ? canonical_values(w) : actor_canonical_values(w, eff.actor)) full = true;
    if (!full && prepare_delta(parent, ph, w, a, eff.actor, d, fp)) {
      built = false;
      len = record_length(d.durable_too, d.nmsg);
      return StepStatus::ok;
    }
    normalise_network(w);
    len = encode(w, out);
    fp = fingerprint(out);
    built = true;
    return StepStatus::ok;
  }
  /// Writes the record of a successor that apply_fingerprinted() left as a delta; returns its length.
  std::size_t assemble(const std::uint8_t* parent_rec, const Delta& d, std::uint8_t* out) const {
    return assemble_delta(parent_rec, d, out);
  }

  // ---- cached steps -------------------------------------------------------------------------------
  // A delivery, a timer or an initiation runs one robot's code, and what that code does is a function
  // of the robot's record (and durable record) and the message's record (or the proposal) alone. The
  // explorer meets the same pair again and again in different states, so it keeps what the step did
  // (LocalStep) in a cache and builds the successor's delta and fingerprint from it without copying the
  // World or running the node. The rest of the state only decides whether the Lamport renaming or the
  // network's merge rule would change anything; either sends the step down the full path
  // (apply_fingerprinted), as does anything the cache cannot hold. Drops and duplications run no node
  // code and are built on the record directly (apply_network_fault). --check-determinism compares
  // every cached successor with the full path's.

  /// What a cached step needs of its parent beyond the record's hashes.
  struct ParentValues {
    std::uint64_t nodes_but[kMaxRobots];  ///< value_bits of the node and durable records of every robot but r
    std::uint64_t msgs_but[kMaxInFlight];  ///< ... of every in-flight message but j
    std::uint64_t msg[kMaxInFlight];       ///< ... of in-flight message j
    std::uint64_t msgs = 0;                ///< ... of every in-flight message
    std::uint64_t nodes = 0;               ///< ... of every robot's records
    bool big = false;                     ///< a Lamport value of 64 or more: no cached steps from here
    // The hash of the parent's header with the message count set to n (bit n of the mask: known).
    mutable std::uint64_t header_hash_known = 0;
    mutable std::uint64_t header_hash[kMaxInFlight + 1];
    std::uint8_t load[kMaxRobots * kMaxRobots];  ///< messages (copies counted) per link, from * robots + to
  };
  void parent_values(const World& w, ParentValues& pv) const {
    pv.big = false;
    pv.header_hash_known = 0;
    std::uint64_t node[kMaxRobots];
    std::uint64_t* msg = pv.msg;
    for (RobotId r = 0; r < n_; ++r) node[r] = value_bits(w.node[r], pv.big) | value_bits(w.durable[r], pv.big);
    std::memset(pv.load, 0, std::size_t{n_} * n_);
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      const Message& m = w.net[i].msg;
      msg[i] = value_bits(m, pv.big);
      pv.load[m.from * n_ + m.to] = static_cast<std::uint8_t>(pv.load[m.from * n_ + m.to] + w.net[i].count);
    }
    value_unions(node, w.nmsg, pv);
  }
  // parent_values()' "all but one" sets, by prefix and suffix unions, from each robot's values
  // (`node`) and each message's (pv.msg).
  void value_unions(const std::uint64_t* node, std::size_t nmsg, ParentValues& pv) const {
    const std::uint64_t* msg = pv.msg;
    std::uint64_t acc = 0;
    for (RobotId r = 0; r < n_; ++r) {
      pv.nodes_but[r] = acc;
      acc |= node[r];
    }
    acc = 0;
    for (RobotId r = n_; r-- > 0;) {
      pv.nodes_but[r] |= acc;
      acc |= node[r];
    }
    pv.nodes = acc;
    acc = 0;
    for (std::size_t i = 0; i < nmsg; ++i) {
      pv.msgs_but[i] = acc;
      acc |= msg[i];
    }
    pv.msgs = acc;
    acc = 0;
    for (std::size_t i = nmsg; i-- > 0;) {
      pv.msgs_but[i] |= acc;
      acc |= msg[i];
    }
  }

  /// One robot's step as the cache keeps it: its records after the step (before any renaming), the
  /// messages it sent and what the properties read of it.
  struct LocalStep {
    static constexpr std::size_t kKeyWords = 1 + kMaxNodeWords + kMaxDurableWords + kMaxMsgWords, kFresh = 6;
    std::uint64_t key[kKeyWords];  ///< kind, robot, durable records present; node, durable, message records
    bool used = false;
    bool cacheable = false;  ///< false: the step is taken on the full path every time
    std::uint64_t node[kMaxNodeWords], durable[kMaxDurableWords];
    std::uint64_t node_hash = 0, durable_hash = 0;
    std::uint64_t values = 0;       ///< value_bits of the new records and messages
    std::uint64_t node_values = 0;  ///< ... of the new records alone
    std::uint8_t nfresh = 0;
    std::uint64_t fresh[kFresh][kMaxMsgWords];  ///< the messages sent, in the order sent
    std::uint8_t fresh_link[kFresh];            ///< their links (from * robots + to)
    std::uint64_t fresh_hash[kFresh];           ///< their message_hash()
    NodeState after{};         ///< the robot after the step (its facts for the properties)
    bool stale_acted = false, commit = false;
    std::uint32_t roles_taken = 0;  ///< role_taken events (roles below 32)
  };
  /// A direct-mapped cache of LocalSteps (a hit compares the whole key).
  class StepCache {
   public:
    explicit StepCache(std::size_t slots_log2 = 14) : slots_(std::size_t{1} << slots_log2) {}
    LocalStep& slot(std::uint64_t hash) { return slots_[hash >> (64 - log2())]; }
    std::uint64_t misses = 0;  ///< steps whose node code ran to fill a slot
   private:
    unsigned log2() const { return static_cast<unsigned>(__builtin_ctzll(slots_.size())); }
    std::vector<LocalStep> slots_;
  };
  /// Whether apply_cached can serve steps of this cluster (the delta path, untimed, renamed numbers,
  /// re-sends absorbed, no inert messages collected from FIFO links; symmetry and ordered timers
  /// already exclude the delta path).
  bool caches_steps() const {
    return delta_ok_ && spec_.bounds.timing == TimingModel::async && spec_.lamport_renaming &&
           spec_.bounds.absorb_resends && !(spec_.collect_inert && spec_.bounds.fifo);
  }
  enum class Cached : std::uint8_t { ok, blocked, full_path };

  static bool cacheable_action(const Action& a) {
    return !a.wide && (a.kind == ActionKind::deliver || a.kind == ActionKind::timer || a.kind == ActionKind::initiate);
  }
  /// apply_fingerprinted() for a delivery, timer or initiation from the cache (a drop or duplication
  /// from the record; `step` stays null): the successor's delta (`d`, record
  /// length `len`) and fingerprint, or blocked, or full_path when the step must take the full path.
  /// `step` is the cached step (for its effects) on ok.
  Cached apply_cached(const World& parent, const std::uint8_t* prec, const RecordHashes& ph, const ParentValues& pv,
                      const Action& a, StepCache& cache, Delta& d, std::size_t& len, std::uint64_t& fp,
                      const LocalStep*& step) const {
    if (pv.big) return Cached::full_path;
    step = nullptr;
    if (a.kind == ActionKind::drop || a.kind == ActionKind::duplicate) return apply_network_fault(parent, prec, ph, pv, a, d, len, fp);
    if (!cacheable_action(a)) return Cached::full_path;
    const Layout& L = lay_;
    const RobotId actor = a.robot;
    const bool durable = parent.crashes_left > 0;
    std::uint64_t key[LocalStep::kKeyWords];
    std::size_t key_words = 0;
    LocalStep& e = cache.slot(local_step_key(durable, prec, ph, a, key, key_words));
    if (!e.used || !same_words(e.key, key, key_words)) {
      ++cache.misses;
      fill_local_step(e, key, parent, a, durable);
    }
    if (!e.cacheable) return Cached::full_path;
    // The Lamport values after the step: canonical already, or the full path renames them.
    // (The robot's old records are replaced, and a delivered message's last copy leaves the network.)
    const bool removed = removes_message(ph, a);
    // A re-send of a message in flight merges with it (absorb()): it adds nothing (`merged`).
    std::uint8_t merged = 0;
    if (!merged_resends(parent.nmsg, ph, a, e, merged)) return Cached::full_path;
    const std::size_t nmerged = merged == 0 ? 0 : bit_count(merged);
    // The new messages that enter the network (`kept`): not merged, and with collect_inert not
    // ignored by their receivers; `gone`: the parent's messages the step made inert.
    std::uint64_t gone = 0;
    std::uint64_t kept[LocalStep::kFresh][kMaxMsgWords];
    const std::uint64_t(*added)[kMaxMsgWords] = kept;
    std::size_t nkept = 0;
    std::uint64_t values = 1 | pv.nodes_but[actor];
    if (!spec_.collect_inert) {
      // (A merged message's values are its twin's, which stays.)
      values |= e.values | (removed ? pv.msgs_but[a.arg] : pv.msgs);
      if (merged == 0) {
        added = e.fresh;
        nkept = e.nfresh;
      } else {
        for (std::size_t k = 0; k < e.nfresh; ++k)
          if (!((merged >> k) & 1)) std::memcpy(kept[nkept++], e.fresh[k], sizeof kept[0]);
      }
    } else if (!inert_after_cached(parent, pv, a, e, removed, merged, gone, kept, nkept, values)) {
      return Cached::full_path;
    }
    if (!gaps_canonical(values)) return Cached::full_path;
    const std::size_t sent_nmsg = parent.nmsg - (removed ? 1u : 0u) + e.nfresh - nmerged;
    // Every new message that did not merge adds a record and adds to its link's load (absorb()'s
    // bounds, so the full path would wait too: decided before the delta is built). Whether the step
    // waits is decided before inert messages leave the network, as in step_plain.
    if (sent_nmsg > kMaxInFlight) return Cached::blocked;
    // (Each new message's link load: the parent's, less the delivered message, plus the new ones
    // before it on that link.)
    const std::size_t delivered_link = a.kind == ActionKind::deliver ? ph.link[a.arg] : SIZE_MAX;
    for (std::size_t k = 0; k < e.nfresh; ++k) {
      if ((merged >> k) & 1) continue;
      const std::size_t link = e.fresh_link[k];
      std::size_t load = pv.load[link] + 1u - (link == delivered_link ? 1u : 0u);
      for (std::size_t i = 0; i < k; ++i) load += !((merged >> i) & 1) && e.fresh_link[i] == link;
      if (load > spec_.bounds.channel_capacity) return Cached::blocked;
    }
    // The delta, as prepare_delta builds it: the header (the message count, and an initiation's
    // budget), the robot's records, the network.
    const std::size_t nmsg = sent_nmsg - (gone == 0 ? 0 : bit_count(gone)) - (e.nfresh - nmerged - nkept);
    copy_words<kMaxHeaderWords>(d.header, prec, L.header_words);
    set_header_field(d.header, nmsg_at(), L.nmsg, nmsg);
    std::uint64_t header_hash;
    static_assert(kMaxInFlight < 64);  // (nmsg <= sent_nmsg <= kMaxInFlight: a bit of the mask)
    if (a.kind == ActionKind::initiate) {
      set_header_field(d.header, actor * L.attempts, L.attempts, parent.attempts_left[actor] - 1u);
      header_hash = component_hash(d.header, L.header_words, kTagHeader);
    } else {  // the parent's header but for the message count: its hash per count, kept per state
      const std::uint64_t bit = std::uint64_t{1} << nmsg;
      if (!(pv.header_hash_known & bit)) {
        pv.header_hash[nmsg] = component_hash(d.header, L.header_words, kTagHeader);
        pv.header_hash_known |= bit;
      }
      header_hash = pv.header_hash[nmsg];
    }
    std::uint64_t h = ph.total - ph.header + header_hash;
    d.actor = actor;
    d.durable_too = durable;
    std::memcpy(d.node, e.node, sizeof d.node);
    h += e.node_hash - ph.node[actor];
    if (durable) {
      std::memcpy(d.durable, e.durable, sizeof d.durable);
      h += e.durable_hash - ph.durable[actor];
    }
    if (!delta_messages(parent.nmsg, ph, a, added, nkept, d, h, gone, true, added == e.fresh ? e.fresh_link : nullptr,
                        added == e.fresh ? e.fresh_hash : nullptr))
      return Cached::full_path;
    fp = h;
    len = record_length(durable, nmsg);
    step = &e;
    return Cached::ok;
  }

  // Which of a cached step's new messages (bit k: e.fresh[k]) are re-sends of a message in flight,
  // which absorb() merges with it (ClusterSpec's absorb_resends, which caches_steps() requires; the
  // network is unordered there, FIFO keeps the full path's rule). False: the full path decides (a
  // twin that the step itself delivers or removes; two equal new messages).
  bool merged_resends(std::size_t parent_nmsg, const RecordHashes& ph, const Action& a, const LocalStep& e,
                      std::uint8_t& merged) const {
    merged = 0;
    if (spec_.bounds.fifo) return true;
    for (std::size_t k = 0; k < e.nfresh; ++k)
      for (std::size_t j = 0; j < parent_nmsg; ++j) {
        if (!key_same_message(e.fresh[k], ph.key[j])) continue;
        if (a.kind == ActionKind::deliver && j == a.arg) return false;
        merged = static_cast<std::uint8_t>(merged | 1u << k);
        break;
      }
    return true;
  }

  // collect_inert on a cached step. Only the actor changed, so only messages to it can have become
  // inert (every other in-flight message was not inert in the parent, whose receiver is unchanged),
  // plus the new ones. Sets `gone` (the parent's messages the actor now ignores forever, the delivered
  // message's remaining copies included) and `kept` (the new messages their receivers do not ignore,
  // in the order sent), and adds to `values` the Lamport value bits of the actor's records and of every
  // message that stays. False: the full path decides (an inert message the robot sent itself, which
  // could merge with one in flight).
  bool inert_after_cached(const World& parent, const ParentValues& pv, const Action& a, const LocalStep& e,
                          bool removed, std::uint8_t merged, std::uint64_t& gone, std::uint64_t (*kept)[kMaxMsgWords],
                          std::size_t& nkept, std::uint64_t& values) const {
    const RobotId actor = a.robot;
    values |= e.node_values;
    gone = 0;
    for (std::size_t j = 0; j < parent.nmsg; ++j) {
      if (removed && j == a.arg) continue;
      const Message& m = parent.net[j].msg;
      if (m.to == actor && ignored_by(e.after, m)) gone |= std::uint64_t{1} << j;
      else values |= pv.msg[j];
    }
    nkept = 0;
    bool big = false;
    for (std::size_t k = 0; k < e.nfresh; ++k) {
      if ((merged >> k) & 1) continue;  // its twin in flight stays (its receiver did not change)
      BitReader br{reinterpret_cast<const std::uint8_t*>(e.fresh[k])};
      InFlight f;
      decode_message(br, f);
      if (f.msg.to == actor) return false;
      if (ignored_by(parent.node[f.msg.to], f.msg)) continue;
      values |= value_bits(f.msg, big);
      std::memcpy(kept[nkept++], e.fresh[k], sizeof kept[0]);
    }
    return true;
  }

  // A drop or a duplication: no robot's code runs; the header (budget, message count) and the acted-on
  // message change. step_plain's rules: a drop never waits, a duplicate waits when its link is full.
  Cached apply_network_fault(const World& parent, const std::uint8_t* prec, const RecordHashes& ph,
                             const ParentValues& pv, const Action& a, Delta& d, std::size_t& len, std::uint64_t& fp) const {
    const Layout& L = lay_;
    const bool drop = a.kind == ActionKind::drop;
    const bool removed = removes_message(ph, a);
    if (drop && removed && !gaps_canonical(1 | pv.nodes | pv.msgs_but[a.arg])) return Cached::full_path;
    if (!drop && pv.load[ph.link[a.arg]] + 1u > spec_.bounds.channel_capacity) return Cached::blocked;
    const std::size_t nmsg = parent.nmsg - (removed ? 1u : 0u);
    copy_words<kMaxHeaderWords>(d.header, prec, L.header_words);
    set_header_field(d.header, nmsg_at(), L.nmsg, nmsg);
    if (drop) set_header_field(d.header, n_ * L.attempts, L.drops, parent.drops_left - 1u);
    else set_header_field(d.header, n_ * L.attempts + L.drops, L.dups, parent.dups_left - 1u);
    std::uint64_t h = ph.total - ph.header + component_hash(d.header, L.header_words, kTagHeader);
    d.actor = kNoRobot;
    d.durable_too = parent.crashes_left > 0;
    if (!delta_messages(parent.nmsg, ph, a, nullptr, 0, d, h)) return Cached::full_path;
    fp = h;
    len = record_length(d.durable_too, nmsg);
    return Cached::ok;
  }

  /// One step without canonicalisation (apply() = step() + canonicalise()).
  StepStatus step(World& w, const Action& a, StepEffects& eff) const {
    if (a.wide) [[unlikely]]
      return step_wide(w, a, eff);
    return step_plain(w, a, eff);
  }

 private:
  // Wide: the same step from the representative with the gap above the new value x one wider (every
  // value above x moved up by one; the renaming maps it back to the parent). Not an attempt start
  // after all (a test mutant may differ from the prediction): nothing new, the narrow step covers it.
  [[gnu::noinline]] StepStatus step_wide(World& w, const Action& a, StepEffects& eff) const {
    const std::uint32_t x = next_attempt_seq(w.node[a.robot]);
    shift_lamport_above(w, x);
    const StepStatus st = step_plain(w, a, eff);
    if (st == StepStatus::ok && w.node[a.robot].seq != x) return StepStatus::blocked;
    return st;
  }

  StepStatus step_plain(World& w, const Action& a, StepEffects& eff) const {
    eff.clear();
    switch (a.kind) {
      case ActionKind::deliver: {
        const Message m = w.net[a.arg].msg;
        remove_copy(w, a.arg);
        Steps::deliver(spec_.team, w.node.data(), w.durable.data(), m, now_for_delivery(), eff);
        if (!absorb(w, m.to, eff.out)) return StepStatus::blocked;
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
        Steps::timer(spec_.team, w.node.data(), w.durable.data(), a.robot, fire_time(w.node[a.robot]), eff);
        if (!absorb(w, a.robot, eff.out)) return StepStatus::blocked;
        break;
      }
      case ActionKind::initiate: {
        const Reject why =
            Steps::initiate(spec_.team, w.node.data(), w.durable.data(), a.robot, spec_.proposals[a.arg], 0, eff);
        (void)why;  // enabled only when idle, and every proposal is valid: always accepted
        w.attempts_left[a.robot] = static_cast<std::uint8_t>(w.attempts_left[a.robot] - 1);
        if (!absorb(w, a.robot, eff.out)) return StepStatus::blocked;
        break;
      }
      case ActionKind::crash: {
        Steps::crash(spec_.team, w.node.data(), w.durable.data(), a.robot,
                     seed_for(a.robot, w.durable[a.robot].incarnation + 1u), 0, eff);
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
    return StepStatus::ok;
  }

  // The cache key of a step (kind, robot, whether durable records are kept; the robot's records and
  // the message's without its count, packed) and its hash; `words` is how many words it uses (a
  // function of key[0], so that comparing that many words compares whole keys; the rest are zero).
  std::uint64_t local_step_key(bool durable, const std::uint8_t* prec, const RecordHashes& ph, const Action& a,
                               std::uint64_t* key, std::size_t& words) const {
    const Layout& L = lay_;
    const RobotId actor = a.robot;
    std::memset(key, 0, 8 * LocalStep::kKeyWords);
    key[0] = static_cast<std::uint64_t>(a.kind) | std::uint64_t{actor} << 8 | std::uint64_t{durable} << 16 |
             (a.kind == ActionKind::initiate ? std::uint64_t{a.arg} << 24 : 0);
    std::size_t at = 1;
    copy_words<kMaxNodeWords>(key + at, prec + 8 * (L.header_words + actor * L.node_words), L.node_words);
    at += L.node_words;
    if (durable) {
      std::memcpy(key + at, prec + 8 * (L.header_words + n_ * L.node_words + actor * L.durable_words),
                  8 * L.durable_words);
      at += L.durable_words;
    }
    if (a.kind == ActionKind::deliver) {
      copy_words<kMaxMsgWords>(key + at, ph.key[a.arg], L.msg_words);
      key[at] &= ~count_mask();
      at += L.msg_words;
    }
    words = at;
    return step_slot_hash(key[0], ph, a, durable);
  }
  // The cache slot of a step, from the component hashes of its records (a hit still compares the
  // whole key; a delivered message's hash includes its count, so that a step may sit in one slot per
  // count, which is harmless).
  static std::uint64_t step_slot_hash(std::uint64_t key0, const RecordHashes& ph, const Action& a, bool durable) {
    const std::uint64_t msg = a.kind == ActionKind::deliver ? ph.msg_base[a.arg] : 0;
    return mum(ph.node[a.robot] ^ key0 * 0x9E3779B97F4A7C15ull, msg ^ (durable ? ph.durable[a.robot] : 0) ^ 0x589965cc75374cc3ull);
  }
  // A cache miss: runs the robot's code on a copy of its records, as step_plain() and
  // actor_canonical_values() do, and keeps the result if the cache can hold it.
  [[gnu::noinline]] void fill_local_step(LocalStep& e, const std::uint64_t* key, const World& parent, const Action& a,
                                         bool durable) const {
    std::memcpy(e.key, key, sizeof e.key);
    e.used = true;
    e.cacheable = false;
    const RobotId r = a.robot;
    std::array<NodeState, kMaxRobots> node;
    std::array<Durable, kMaxRobots> dur;
    node[r] = parent.node[r];
    dur[r] = parent.durable[r];
    StepEffects eff;
    if (a.kind == ActionKind::deliver)
      Steps::deliver(spec_.team, node.data(), dur.data(), parent.net[a.arg].msg, now_for_delivery(), eff);
    else if (a.kind == ActionKind::timer)
      Steps::timer(spec_.team, node.data(), dur.data(), r, fire_time(node[r]), eff);
    else
      (void)Steps::initiate(spec_.team, node.data(), dur.data(), r, spec_.proposals[a.arg], 0, eff);
    if (eff.out.messages.size() > LocalStep::kFresh) return;
    abstract_time(node[r]);
    if (!durable) dur[r] = Durable{};
    bool big = false;
    e.values = e.node_values = value_bits(node[r], big) | value_bits(dur[r], big);
    std::uint64_t bad = 0;
    {
      BitWriter nw{e.node};
      pack_node(node[r], 0, nw);
      bad |= nw.bad;
      BitWriter dw{e.durable};
      pack_durable(dur[r], dw);
      bad |= dw.bad;
    }
    e.node_hash = component_hash(e.node, lay_.node_words, kTagNode + r);
    e.durable_hash = component_hash(e.durable, lay_.durable_words, kTagDurable + r);
    e.nfresh = static_cast<std::uint8_t>(eff.out.messages.size());
    for (std::size_t k = 0; k < e.nfresh; ++k) {
      const Message& m = eff.out.messages[k];
      e.values |= value_bits(m, big);
      InFlight f;
      f.msg = m;
      e.fresh[k][1] = 0;
      pack_message(f, e.fresh[k], bad);
      e.fresh_link[k] = static_cast<std::uint8_t>(link_of(e.fresh[k]));
      e.fresh_hash[k] = message_hash(e.fresh[k]);
    }
    if (big || bad) return;  // the full path renames, or reports the field that does not fit
    e.after = node[r];
    e.stale_acted = eff.stale_acted;
    e.commit = false;
    e.roles_taken = 0;
    for (const Event& ev : eff.out.events) {
      if (ev.kind == EventKind::swap_committed) e.commit = true;
      if (ev.kind == EventKind::role_taken && ev.role < 32) e.roles_taken |= 1u << ev.role;
    }
    e.cacheable = true;
  }
  // Writes a field of `width` bits at bit `at` of a header record (pack_header's field order: each
  // robot's attempts, drops, dups, crashes, partitions, the message count).
  [[gnu::always_inline]] static void set_header_field(std::uint64_t* header, unsigned at, unsigned width, std::uint64_t value) {
    if (width == 0) return;
    const unsigned off = at & 63;
    const std::uint64_t field = (std::uint64_t{1} << width) - 1, v = value & field;
    std::uint64_t& lo = header[at >> 6];
    lo = (lo & ~(field << off)) | v << off;
    if (off + width > 64) {  // the field runs into the next word
      std::uint64_t& hi = header[(at >> 6) + 1];
      const unsigned spill = off + width - 64;
      hi = (hi & ~((std::uint64_t{1} << spill) - 1)) | v >> (64 - off);
    }
  }
  // Bytes of a record with `nmsg` message records (and durable records, if kept).
  std::size_t record_length(bool durable, std::size_t nmsg) const {
    const Layout& L = lay_;
    return 8 * (L.header_words + n_ * L.node_words + (durable ? n_ * L.durable_words : 0) + nmsg * L.msg_words);
  }
  unsigned nmsg_at() const {
    const Layout& L = lay_;
    return n_ * L.attempts + L.drops + L.dups + L.crashes + L.partitions;
  }

  // ---- Lamport gaps (the wide steps) ------------------------------------------------------------

  // The value the robot's next attempt takes (Node::start_attempt: its highest value heard + 1).
  std::uint32_t next_attempt_seq(const NodeState& s) const {
    const bool hardened = spec_.team.variant == Variant::hardened;
    return (hardened && s.attempt.seq > s.seq ? s.attempt.seq : s.seq) + 1;
  }
  // Whether firing this timer starts an attempt (Node::on_timer): a retry after backoff, or a repair.
  bool timer_starts_attempt(const NodeState& s) const {
    return s.phase == Phase::backoff ||
           (s.phase == Phase::idle && s.role == kNoRole && spec_.team.variant == Variant::hardened);
  }
  // The Lamport fields of each kind of record (S: the record type, const or not).
  template <class S, class F>
  static void node_lamport(S& s, F&& f) {
    f(s.attempt.seq);
    f(s.last_decided.seq);
    f(s.seq);
  }
  template <class D, class F>
  static void durable_lamport(D& d, F&& f) {
    f(d.promised.seq);
    f(d.last_decided.seq);
  }
  template <class M, class F>
  static void message_lamport(M& m, F&& f) {
    f(m.attempt.seq);
    f(m.hint_seq);
  }
  template <class W, class F>  // W: World or const World
  void for_each_lamport(W& w, F&& f) const {
    for (RobotId r = 0; r < n_; ++r) {
      node_lamport(w.node[r], f);
      durable_lamport(w.durable[r], f);
    }
    for (std::size_t i = 0; i < w.nmsg; ++i) message_lamport(w.net[i].msg, f);
  }
  // The Lamport values of one record as a bit set (bit v: value v); `big` when one is 64 or more.
  static std::uint64_t value_bits(const NodeState& s, bool& big) {
    return bits_of([&](auto&& f) { node_lamport(s, f); }, big);
  }
  static std::uint64_t value_bits(const Durable& d, bool& big) {
    return bits_of([&](auto&& f) { durable_lamport(d, f); }, big);
  }
  static std::uint64_t value_bits(const Message& m, bool& big) {
    return bits_of([&](auto&& f) { message_lamport(m, f); }, big);
  }
  template <class Each>
  static std::uint64_t bits_of(Each&& each, bool& big) {
    std::uint64_t bits = 0;
    each([&](std::uint32_t v) {
      big = big || v >= 64;
      bits |= std::uint64_t{1} << (v & 63);
    });
    return bits;
  }
  // Whether values (as value_bits, all below 64, with 0) are canonical under rename_lamport: no
  // two missing values in a row below the highest.
  static bool gaps_canonical(std::uint64_t bits) {
    const int top = 63 - __builtin_clzll(bits | 1);
    const std::uint64_t below = top >= 63 ? ~0ull : (std::uint64_t{1} << (top + 1)) - 1;
    const std::uint64_t holes = ~bits & below;
    return (holes & (holes >> 1)) == 0;
  }
  void shift_lamport_above(World& w, std::uint32_t x) const {
    for_each_lamport(w, [&](std::uint32_t& v) {
      if (v > x) ++v;
    });
  }
  // The Lamport values of one World, gathered on first use (most states never ask).
  struct LamportGaps {
    bool ready = false, big = false;
    std::uint64_t bits = 0;  ///< values below 64
    [[gnu::noinline]] void gather(const Cluster& c, const World& w) {
      ready = true;
      c.for_each_lamport(w, [&](const std::uint32_t& x) {
        if (x < 64) bits |= std::uint64_t{1} << x;
        else big = true;
      });
    }
    bool present(const Cluster& c, const World& w, std::uint32_t v) {
      if (!ready) gather(c, w);
      if (v < 64) return (bits >> v) & 1u;
      if (!big) return false;
      bool found = false;
      c.for_each_lamport(w, [&](const std::uint32_t& x) { found = found || x == v; });
      return found;
    }
    bool below_gap_of_two(const Cluster& c, const World& w, RobotId r) {
      if (!c.spec_.lamport_renaming || !c.spec_.lamport_wide_steps) return false;
      const std::uint32_t x = c.next_attempt_seq(w.node[r]);
      return !present(c, w, x) && present(c, w, x + 1);
    }
  };

 public:

  // ---- abstraction ------------------------------------------------------------------------------

  /// Maps a World to the canonical representative of its abstract state (idempotent).
  void canonicalise(World& w) const {
    collect_inert(w);
    canonical_values(w);
    normalise_network(w);
  }

  /// One robot's time values under the timing model (see docs/verification.md, "Time abstraction").
  void abstract_time(NodeState& s) const {
    if (spec_.bounds.timing == TimingModel::bounded) {
      // Relative deadlines, rounded up to whole quanta (discrete time).
      if (s.deadline != kNever) {
        const TimeUs q = spec_.bounds.quantum_us;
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

  /// canonical_values() after a step that changed only `actor`'s records (if any) and the network of
  /// a canonical World: every other robot's values are canonical already.
  bool actor_canonical_values(World& w, RobotId actor) const {
    if (actor != kNoRobot) {
      abstract_time(w.node[actor]);
      if (w.crashes_left == 0) w.durable[actor] = Durable{};
    }
    bool changed = rename_lamport(w);
    if (spec_.bounds.timing == TimingModel::ordered_timers) {
      compact_ranks(w);
      changed = true;
    }
    return changed;
  }

  /// canonicalise() but for the order of the network. Returns true if Lamport numbers were renamed or
  /// timer ranks renumbered (values outside the stepping robot changed).
  bool canonical_values(World& w) const {
    const Bounds& b = spec_.bounds;
    for (RobotId r = 0; r < n_; ++r) abstract_time(w.node[r]);
    if (w.crashes_left == 0)  // durable records are only ever read by a restart
      for (RobotId r = 0; r < n_; ++r) w.durable[r] = Durable{};
    bool changed = rename_lamport(w);
    if (b.timing == TimingModel::ordered_timers) {
      compact_ranks(w);
      changed = true;
    }
    return changed;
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
    BitReader br{in};
    decode_header(br, w);
    for (RobotId r = 0; r < n_; ++r) decode_node(br, r, w.node[r], w.timer_rank[r]);
    decode_durables(br, w);
    for (std::size_t k = 0; k < w.nmsg; ++k) decode_message(br, w.net[k]);
  }

  /// expand_record()'s cache of decoded header, node and message records (the explorer decodes every
  /// state it expands, and most of their records have been decoded before).
  class DecodeCache {
   public:
    DecodeCache() : nodes_(kSlots), msgs_(kSlots) {}
   private:
    friend class Cluster;
    static constexpr unsigned kLog2 = 12;
    static constexpr std::size_t kSlots = std::size_t{1} << kLog2;
    // Besides the decoded record, what parent_values() reads of it.
    // (Slots start on cache lines: one load touches as few as it can.)
    struct alignas(64) NodeSlot {
      std::uint64_t words[kMaxNodeWords];
      RobotId robot = kNoRobot;
      std::uint8_t rank = 0;
      bool big = false;
      std::uint64_t values = 0;
      NodeState s{};
    };
    struct HeaderSlot {  // the budgets and the message count, named as in World
      std::uint64_t words[kMaxHeaderWords];
      bool used = false;
      std::uint8_t drops_left = 0, dups_left = 0, crashes_left = 0, partitions_left = 0, nmsg = 0;
      std::array<std::uint8_t, kMaxRobots> attempts_left{};
    };
    struct alignas(64) MsgSlot {
      std::uint64_t words[kMaxMsgWords];
      bool used = false;
      bool big = false;
      std::uint8_t link = 0;
      std::uint64_t values = 0;
      InFlight f{};
    };
    std::vector<NodeSlot> nodes_;
    std::vector<MsgSlot> msgs_;
    std::vector<HeaderSlot> headers_ = std::vector<HeaderSlot>(kHeaderSlots);
    static constexpr std::size_t kHeaderSlots = 256;
  };
  /// decode(in, w), hash_record(in, h) and, with `pv`, parent_values(w, *pv) in one pass, through a
  /// cache of decoded records: how the explorer opens a state to expand it. Each component's hash is
  /// computed once and also picks its slot in the decode cache, whose slots keep what parent_values()
  /// needs of a record.
  void expand_record(const std::uint8_t* in, World& w, DecodeCache& dc, RecordHashes& h, ParentValues* pv) const {
    const Layout& L = lay_;
    constexpr unsigned kShift = 64 - DecodeCache::kLog2;
    BitReader br{in};
    std::size_t at = L.header_words;
    h.header = component_hash(in, L.header_words, kTagHeader);
    {
      std::uint64_t words[kMaxHeaderWords];
      copy_words<kMaxHeaderWords>(words, in, L.header_words);
      auto& slot = dc.headers_[h.header >> (64 - 8)];
      static_assert(DecodeCache::kHeaderSlots == 256);
      if (!slot.used || !same_words(slot.words, words, L.header_words)) {
        World hw;
        decode_header(br, hw);
        copy_words<kMaxHeaderWords>(slot.words, words, L.header_words);
        slot.used = true;
        copy_header_fields(slot, hw);
      }
      w.robots = n_;
      copy_header_fields(w, slot);
    }
    std::uint64_t total = h.header;
    bool big = false;
    std::uint64_t values[kMaxRobots];
    for (RobotId r = 0; r < n_; ++r, at += L.node_words) {
      std::uint64_t words[kMaxNodeWords];
      copy_words<kMaxNodeWords>(words, in + 8 * at, L.node_words);
      const std::uint64_t ch = component_hash(words, L.node_words, kTagNode + r);
      h.node[r] = ch;
      total += ch;
      auto& slot = dc.nodes_[ch >> kShift];
      if (slot.robot != r || !same_words(slot.words, words, L.node_words)) fill_node_slot(slot, words, r);
      w.node[r] = slot.s;
      w.timer_rank[r] = slot.rank;
      values[r] = slot.values;
      big = big || slot.big;
    }
    br.word = at;
    decode_durables(br, w);
    if (w.crashes_left > 0) {
      for (RobotId r = 0; r < n_; ++r, at += L.durable_words) {
        h.durable[r] = component_hash(in + 8 * at, L.durable_words, kTagDurable + r);
        total += h.durable[r];
      }
    }
    if (pv)
      for (RobotId r = 0; r < n_; ++r) values[r] |= value_bits(w.durable[r], big);
    h.msg_at = at;
    const bool fifo = spec_.bounds.fifo;
    if (fifo) std::memset(h.on_link, 0, std::size_t{n_} * n_);
    if (pv) std::memset(pv->load, 0, std::size_t{n_} * n_);
    for (std::size_t j = 0; j < w.nmsg; ++j, at += L.msg_words) {
      std::uint64_t* key = h.key[j];
      key[1] = 0;
      copy_words<kMaxMsgWords>(key, in + 8 * at, L.msg_words);
      // The slot goes by the hash at link position 0 (every message's hash without FIFO).
      const std::uint64_t ch = message_hash(key);
      auto& slot = dc.msgs_[ch >> kShift];
      if (!slot.used || !same_words(slot.words, key, L.msg_words)) fill_msg_slot(slot, key);
      w.net[j] = slot.f;
      h.link[j] = slot.link;
      h.msg_base[j] = h.msg[j] = ch;
      if (fifo) {
        h.pos[j] = h.on_link[slot.link]++;
        h.msg[j] = at_position(ch, h.pos[j]);
      }
      total += h.msg[j];
      if (pv) {
        pv->msg[j] = slot.values;
        big = big || slot.big;
        pv->load[slot.link] = static_cast<std::uint8_t>(pv->load[slot.link] + slot.f.count);
      }
    }
    h.total = total;
    if (pv) {
      pv->big = big;
      pv->header_hash_known = 0;
      value_unions(values, w.nmsg, *pv);
    }
  }

  template <class To, class From>
  static void copy_header_fields(To& to, const From& from) {
    to.drops_left = from.drops_left;
    to.dups_left = from.dups_left;
    to.crashes_left = from.crashes_left;
    to.partitions_left = from.partitions_left;
    to.nmsg = from.nmsg;
    to.attempts_left = from.attempts_left;
  }
  void fill_node_slot(typename DecodeCache::NodeSlot& slot, const std::uint64_t* words, RobotId r) const {
    BitReader nr{reinterpret_cast<const std::uint8_t*>(words)};
    decode_node(nr, r, slot.s, slot.rank);
    std::memcpy(slot.words, words, 8 * lay_.node_words);
    slot.robot = r;
    slot.big = false;
    slot.values = value_bits(slot.s, slot.big);
  }
  void fill_msg_slot(typename DecodeCache::MsgSlot& slot, const std::uint64_t* words) const {
    BitReader mr{reinterpret_cast<const std::uint8_t*>(words)};
    decode_message(mr, slot.f);
    std::memcpy(slot.words, words, 8 * lay_.msg_words);
    slot.used = true;
    slot.big = false;
    slot.values = value_bits(slot.f.msg, slot.big);
    slot.link = static_cast<std::uint8_t>(slot.f.msg.from * n_ + slot.f.msg.to);
  }

  /// Encoded size of one message record, and the record itself (used as a fairness label).
  std::size_t message_record(const InFlight& f, std::uint8_t* out, bool with_count) const {
    std::uint64_t key[2] = {0, 0};
    std::uint64_t bad = 0;
    pack_message(f, key, bad);
    if (!with_count) key[0] &= ~count_mask();
    std::memcpy(out, key, 8 * lay_.msg_words);
    return 8 * lay_.msg_words;
  }

 private:
  // Encodings are word-aligned bit fields: a header, a record per node (and per durable record while a
  // crash is in the budget), a record per in-flight message. Widths follow from the spec (see
  // build_layout); a value that does not fit is a bug, reported rather than silently aliased.
  static constexpr std::size_t kScratchWords = kMaxHeaderWords + kMaxRobots * (kMaxNodeWords + 1) + kMaxInFlight * kMaxMsgWords;
  static constexpr std::size_t kScratch = 8 * kScratchWords;

  struct Layout {
    unsigned seq = 8, inc = 0, robot = 0, from = 0, role = 0, attempts = 0, drops = 0, dups = 0, crashes = 0,
             partitions = 0, nmsg = 0, code = 1, rng = 0, resends = 0, retries = 0, repairs = 0, age = 0, count = 1;
    std::size_t header_words = 1, node_words = 1, durable_words = 1, msg_words = 1;
  };

  struct BitWriter {
    std::uint64_t* out;
    std::size_t word = 0;
    unsigned pos = 0;
    std::uint64_t acc = 0;
    std::uint64_t bad = 0;  ///< non-zero if a value did not fit its width
    [[gnu::always_inline]] void put(std::uint64_t v, unsigned w) {
      bad |= w >= 64 ? 0 : v >> w;
      if (w == 0) return;
      acc |= v << pos;
      if (pos + w >= 64) {
        out[word++] = acc;
        acc = pos ? v >> (64 - pos) : 0;
        pos = pos + w - 64;
      } else {
        pos += w;
      }
    }
    [[gnu::always_inline]] void align() {
      if (pos) {
        out[word++] = acc;
        acc = 0;
        pos = 0;
      }
    }
  };
  struct BitReader {
    const std::uint8_t* in;
    std::size_t word = 0;
    unsigned pos = 0;
    [[gnu::always_inline]] std::uint64_t load(std::size_t i) const {
      std::uint64_t v;
      std::memcpy(&v, in + 8 * i, 8);
      return v;
    }
    [[gnu::always_inline]] std::uint64_t get(unsigned w) {
      if (w == 0) return 0;
      std::uint64_t v = load(word) >> pos;
      if (pos + w > 64) v |= load(word + 1) << (64 - pos);
      pos += w;
      if (pos >= 64) {
        ++word;
        pos -= 64;
      }
      return w == 64 ? v : v & ((std::uint64_t{1} << w) - 1);
    }
    void align() {
      if (pos) {
        ++word;
        pos = 0;
      }
    }
  };

  // decode()'s parts, each reading one record (header, node, the durable records, message).
  void decode_header(BitReader& br, World& w) const {
    const Layout& L = lay_;
    w.robots = n_;
    for (RobotId r = 0; r < n_; ++r) w.attempts_left[r] = static_cast<std::uint8_t>(br.get(L.attempts));
    w.drops_left = static_cast<std::uint8_t>(br.get(L.drops));
    w.dups_left = static_cast<std::uint8_t>(br.get(L.dups));
    w.crashes_left = static_cast<std::uint8_t>(br.get(L.crashes));
    w.partitions_left = static_cast<std::uint8_t>(br.get(L.partitions));
    w.nmsg = static_cast<std::uint8_t>(br.get(L.nmsg));
    br.align();
  }
  void decode_node(BitReader& br, RobotId r, NodeState& s, std::uint8_t& timer_rank) const {
    const Layout& L = lay_;
    const bool bounded = spec_.bounds.timing == TimingModel::bounded;
    const auto code = static_cast<std::uint8_t>(br.get(L.code));
    timer_rank = 0;
    if (code == 0) {
      s.deadline = kNever;
    } else if (bounded) {
      s.deadline = static_cast<TimeUs>(code - 1) * spec_.bounds.quantum_us;
    } else {
      s.deadline = 0;
      if (spec_.bounds.timing == TimingModel::ordered_timers) timer_rank = code;
    }
    get_attempt(br, s.attempt);
    get_attempt(br, s.last_decided);
    s.seq = static_cast<std::uint32_t>(br.get(L.seq));
    s.rng = bounded ? static_cast<std::uint32_t>(br.get(L.rng)) : 1u;
    s.incarnation = static_cast<std::uint16_t>(br.get(L.inc));
    s.acks = static_cast<std::uint16_t>(br.get(n_));
    s.self = r;
    s.role = get_role(br);
    s.role_before = get_role(br);
    s.phase = static_cast<Phase>(br.get(3));
    s.resends = static_cast<std::uint8_t>(br.get(L.resends));
    s.retries_left = static_cast<std::uint8_t>(br.get(L.retries));
    s.flags = static_cast<std::uint8_t>(br.get(3));
    s.repairs = static_cast<std::uint8_t>(br.get(L.repairs));
    s.plan = Assignment{};
    for (RobotId k = 0; k < n_; ++k) s.plan[k] = get_role(br);
    br.align();
  }
  void decode_durables(BitReader& br, World& w) const {
    const Layout& L = lay_;
    if (w.crashes_left > 0) {
      for (RobotId r = 0; r < n_; ++r) {
        Durable& d = w.durable[r];
        d.incarnation = static_cast<std::uint16_t>(br.get(L.inc));
        get_attempt(br, d.promised);
        get_attempt(br, d.last_decided);
        d.last_committed = br.get(1) != 0;
        br.align();
      }
    } else {
      for (RobotId r = 0; r < n_; ++r) w.durable[r] = Durable{};
    }
  }
  void decode_message(BitReader& br, InFlight& f) const {
    const Layout& L = lay_;
    Message& m = f.msg;
    m = Message{};
    f.count = static_cast<std::uint8_t>(br.get(L.count));
    m.type = static_cast<MsgType>(br.get(4));
    m.from = static_cast<RobotId>(br.get(L.from));
    m.to = static_cast<RobotId>(br.get(L.from));
    m.sender_incarnation = static_cast<std::uint16_t>(br.get(L.inc));
    get_attempt(br, m.attempt);
    m.role = get_role(br);
    m.detail = static_cast<std::uint8_t>(br.get(2));
    m.hint_seq = static_cast<std::uint32_t>(br.get(L.seq));
    f.age = static_cast<std::uint8_t>(br.get(L.age));
    for (RobotId j = 0; j < n_; ++j) m.plan[j] = get_role(br);
    m.team = spec_.team.team_id;
    br.align();
  }
  static bool same_words(const std::uint64_t* a, const std::uint64_t* b, std::size_t n) {
    std::uint64_t diff = 0;
    for (std::size_t i = 0; i < n; ++i) diff |= a[i] ^ b[i];
    return diff == 0;
  }

  static unsigned bits_for(std::uint64_t max_value) {
    return max_value == 0 ? 0u : static_cast<unsigned>(64 - __builtin_clzll(max_value));
  }
  void build_layout() {
    const Bounds& b = spec_.bounds;
    const TeamConfig& t = spec_.team;
    Layout& L = lay_;
    // Lamport values are renamed so that every gap is at most two, starting from 0 (rename_lamport):
    // the largest is at most twice the number of distinct values a World holds.
    L.seq = bits_for(2u * (5u * n_ + 2u * kMaxInFlight + 1u));
    L.inc = bits_for(b.crashes);  // every crash adds one incarnation to one robot
    L.robot = bits_for(n_);       // 0..n-1, n = none
    L.from = bits_for(n_ - 1u);
    L.role = bits_for(t.roles);   // 0..roles-1, roles = none
    L.attempts = bits_for(b.attempts);
    L.drops = bits_for(b.drops);
    L.dups = bits_for(b.dups);
    L.crashes = bits_for(b.crashes);
    L.partitions = bits_for(b.partitions);
    L.nmsg = bits_for(kMaxInFlight);
    const bool bounded = b.timing == TimingModel::bounded;
    L.code = bounded ? 8u : b.timing == TimingModel::ordered_timers ? bits_for(n_) : 1u;
    L.rng = bounded ? 32u : 0u;
    L.resends = bits_for(t.timing.max_resends);
    L.retries = bits_for(t.timing.lock_retries);
    L.repairs = bits_for(t.timing.max_repairs);
    L.age = bounded ? bits_for(b.max_delay) : 0u;
    L.count = bits_for(1u + b.dups);
    const std::size_t attempt = L.seq + L.inc + L.robot;
    const std::size_t header = n_ * L.attempts + L.drops + L.dups + L.crashes + L.partitions + L.nmsg;
    const std::size_t node = L.code + 2 * attempt + L.seq + L.rng + L.inc + n_ + 2 * L.role + 3 + L.resends + L.retries + 3 + L.repairs +
                             n_ * L.role;
    const std::size_t durable = L.inc + 2 * attempt + 1;
    const std::size_t msg = L.count + 4 + 2 * L.from + L.inc + attempt + L.role + 2 + L.seq + L.age + n_ * L.role;
    auto words = [](std::size_t bits) { return bits == 0 ? std::size_t{1} : (bits + 63) / 64; };
    L.header_words = words(header);
    L.node_words = words(node);
    L.durable_words = words(durable);
    L.msg_words = words(msg);
    if (L.header_words > kMaxHeaderWords || L.node_words > kMaxNodeWords || L.msg_words > kMaxMsgWords ||
        L.durable_words > kMaxDurableWords)
      throw std::invalid_argument("the explorer's state encoding cannot hold this configuration");
  }
  std::uint64_t count_mask() const { return (std::uint64_t{1} << lay_.count) - 1; }

  [[gnu::always_inline]] std::uint64_t role_code(RoleId r, std::uint64_t& bad) const {
    if (r == kNoRole) return spec_.team.roles;
    bad |= r >= spec_.team.roles ? 1u : 0u;
    return r;
  }
  [[gnu::always_inline]] RoleId get_role(BitReader& br) const {
    const auto v = static_cast<RoleId>(br.get(lay_.role));
    return v == spec_.team.roles ? kNoRole : v;
  }
  [[gnu::always_inline]] void put_attempt(BitWriter& bw, const Attempt& a) const {
    bw.put(a.seq, lay_.seq);
    bw.put(a.incarnation, lay_.inc);
    bw.put(a.initiator == kNoRobot ? n_ : a.initiator, lay_.robot);
    bw.bad |= a.initiator != kNoRobot && a.initiator >= n_ ? 1u : 0u;
  }
  [[gnu::always_inline]] void get_attempt(BitReader& br, Attempt& a) const {
    a.seq = static_cast<std::uint32_t>(br.get(lay_.seq));
    a.incarnation = static_cast<std::uint16_t>(br.get(lay_.inc));
    const auto i = static_cast<RobotId>(br.get(lay_.robot));
    a.initiator = i == n_ ? kNoRobot : i;
  }
  // One message as msg_words words; the count is the lowest field of word 0, and messages are ordered
  // by comparing the last word first, so that the count is the least significant part of the order.
  [[gnu::always_inline]] void pack_message(const InFlight& f, std::uint64_t* key, std::uint64_t& bad) const {
    const Layout& L = lay_;
    const Message& m = f.msg;
    BitWriter bw{key};
    bw.put(f.count, L.count);
    bw.put(static_cast<std::uint8_t>(m.type), 4);
    bw.put(m.from, L.from);
    bw.put(m.to, L.from);
    bw.put(m.sender_incarnation, L.inc);
    put_attempt(bw, m.attempt);
    bw.put(role_code(m.role, bw.bad), L.role);
    bw.put(m.detail, 2);
    bw.put(m.hint_seq, L.seq);
    bw.put(f.age, L.age);
    for (RobotId j = 0; j < n_; ++j) bw.put(role_code(m.plan[j], bw.bad), L.role);
    bw.align();
    if (L.msg_words == 2 && bw.word == 1) key[1] = 0;
    bad |= bw.bad;
  }
  bool key_less(const std::uint64_t* a, const std::uint64_t* b) const {
    for (std::size_t j = lay_.msg_words; j-- > 0;)
      if (a[j] != b[j]) return a[j] < b[j];
    return false;
  }
  // FIFO order: by (from, to), the fields right after the count and the type in word 0.
  bool link_less(const std::uint64_t* a, const std::uint64_t* b) const {
    const unsigned at = lay_.count + 4, w = lay_.from;
    const std::uint64_t mask = (std::uint64_t{1} << w) - 1;
    const std::uint64_t fa = (a[0] >> at) & mask, fb = (b[0] >> at) & mask;
    if (fa != fb) return fa < fb;
    return ((a[0] >> (at + w)) & mask) < ((b[0] >> (at + w)) & mask);
  }
  bool key_same_message(const std::uint64_t* a, const std::uint64_t* b) const {
    for (std::size_t j = lay_.msg_words; j-- > 1;)
      if (a[j] != b[j]) return false;
    return ((a[0] ^ b[0]) & ~count_mask()) == 0;
  }

  // The link (from * robots + to) of a packed message record.
  std::size_t link_of(const std::uint64_t* key) const {
    const unsigned at = lay_.count + 4, w = lay_.from;
    const std::uint64_t mask = (std::uint64_t{1} << w) - 1;
    return static_cast<std::size_t>(((key[0] >> at) & mask) * n_ + ((key[0] >> (at + w)) & mask));
  }
  // The crash budget (it decides whether durable records are present) and the message count of a record.
  void header_counts(const std::uint8_t* rec, std::uint8_t& crashes, std::uint8_t& nmsg) const {
    const Layout& L = lay_;
    BitReader br{rec};
    for (RobotId r = 0; r < n_; ++r) br.get(L.attempts);
    br.get(L.drops);
    br.get(L.dups);
    crashes = static_cast<std::uint8_t>(br.get(L.crashes));
    br.get(L.partitions);
    nmsg = static_cast<std::uint8_t>(br.get(L.nmsg));
  }

  // Set bits of a mask that is usually empty (without -mpopcnt, __builtin_popcount is a call).
  static std::size_t bit_count(std::uint64_t m) {
    std::size_t n = 0;
    for (; m != 0; m &= m - 1) ++n;
    return n;
  }
  // memcpy of n <= Max words for the small n of records: constant-size copies, which the compiler
  // inlines (a call to memcpy costs more than copying one or two words).
  template <std::size_t Max>
  [[gnu::always_inline]] static void copy_words(void* dst, const void* src, std::size_t n) {
    static_assert(Max >= 2);
    if (n == 1) return void(std::memcpy(dst, src, 8));
    if constexpr (Max == 2) {
      std::memcpy(dst, src, 16);
    } else {
      if (n == 2) return void(std::memcpy(dst, src, 16));
      if (n == 3) return void(std::memcpy(dst, src, 24));
      std::memcpy(dst, src, 8 * n);
    }
  }

  // Component hashes (see fingerprint()): wyhash's construction for short inputs (its constants and
  // its multiply-and-fold mixer), keyed by the component's kind and slot: two words per multiply, where
  // SplitMix64's finaliser chained per word took three times the instructions.
  static constexpr std::uint64_t kTagHeader = 1, kTagNode = 0x10, kTagDurable = 0x20, kTagMessage = 0x100;
  // The 128-bit product of a and b, its halves xor-ed.
  [[gnu::always_inline]] static std::uint64_t mum(std::uint64_t a, std::uint64_t b) {
#ifdef __SIZEOF_INT128__
    __extension__ using U128 = unsigned __int128;  // (__extension__: a GCC/Clang type, not ISO C++)
    const U128 p = static_cast<U128>(a) * b;
    return static_cast<std::uint64_t>(p) ^ static_cast<std::uint64_t>(p >> 64);
#else
    const std::uint64_t al = a & 0xFFFFFFFFu, ah = a >> 32, bl = b & 0xFFFFFFFFu, bh = b >> 32;
    const std::uint64_t ll = al * bl, lh = al * bh, hl = ah * bl, hh = ah * bh;
    const std::uint64_t mid = (ll >> 32) + (lh & 0xFFFFFFFFu) + (hl & 0xFFFFFFFFu);
    const std::uint64_t lo = (mid << 32) | (ll & 0xFFFFFFFFu);
    const std::uint64_t hi = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
    return lo ^ hi;
#endif
  }
  [[gnu::always_inline]] static std::uint64_t component_hash(const void* words, std::size_t n, std::uint64_t tag) {
    constexpr std::uint64_t kP0 = 0xa0761d6478bd642full, kP1 = 0xe7037ed1a0b428dbull, kP2 = 0x8ebc6af09c88c6e3ull,
                            kP3 = 0x589965cc75374cc3ull;
    const auto* b = static_cast<const std::uint8_t*>(words);
    std::uint64_t seed = tag * 0x9E3779B97F4A7C15ull ^ kP0;
    std::size_t i = 0;
    for (; i + 1 < n; i += 2) {
      std::uint64_t v0, v1;
      std::memcpy(&v0, b + 8 * i, 8);
      std::memcpy(&v1, b + 8 * i + 8, 8);
      seed = mum(v0 ^ kP1, v1 ^ seed);
    }
    if (i < n) {
      std::uint64_t v0;
      std::memcpy(&v0, b + 8 * i, 8);
      seed = mum(v0 ^ kP1, kP2 ^ seed);
    }
    return mum(kP1 ^ (8 * n), seed ^ kP3);
  }

  // A message record's component hash, and (FIFO) its hash at a position on its link: derived from
  // the first with one multiply, so that a step that moves a link's messages up re-hashes cheaply.
  std::uint64_t message_hash(const std::uint64_t* key) const { return component_hash(key, lay_.msg_words, kTagMessage); }
  static std::uint64_t at_position(std::uint64_t base, std::size_t pos) {
    return pos == 0 ? base : mum(base ^ 0xe7037ed1a0b428dbull, (pos * 0x9E3779B97F4A7C15ull) ^ 0x589965cc75374cc3ull);
  }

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
  // Whether w.net[i]'s receiver ignores it forever (collect_inert; the constructor refuses node types
  // without the rule, so false for them is never used).
  bool inert(const World& w, std::size_t i) const {
    const Message& m = w.net[i].msg;
    return ignored_by(w.node[m.to], m);
  }
  bool ignored_by(const NodeState& receiver, const Message& m) const {
    if constexpr (has_ignores_forever<NodeT>::value) {
      return NodeT::ignores_forever(spec_.team, receiver, m);
    } else {
      (void)receiver, (void)m;
      return false;
    }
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

  // After a node step (ProtocolStep ran the code and persisted): stamp the timer order, and put the
  // output on the network.
  bool absorb(World& w, RobotId r, const Output& out) const {
    note_timer(w, r);
    for (const Message& m : out.messages) {
      bool merged = false;
      if (!spec_.bounds.fifo) {
        // An identical message already in flight absorbs a re-send: the network carries at most one
        // copy of each distinct message apart from those the duplication fault makes.
        for (std::size_t i = 0; i < w.nmsg; ++i)
          if (w.net[i].age == 0 && w.net[i].msg == m) {
            merged = true;
            if (!spec_.bounds.absorb_resends) {
              if (link_load(w, m.from, m.to) >= spec_.bounds.channel_capacity) return false;
              w.net[i].count = static_cast<std::uint8_t>(w.net[i].count + 1);
            }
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

  // Lamport numbers matter only through their order, equality and "+1": renaming them by an
  // order-preserving map that keeps 0 and shrinks every gap of two or more to exactly two preserves
  // every comparison a step makes. What it loses, whether a gap of two was two or more, matters only
  // to a step that creates a value inside it: for_each_action lists that step's wide variant too.
  bool rename_lamport(World& w) const {
    if (!spec_.lamport_renaming) return false;
    {
      // Fast path: every value below 64 and no gap of more than two: already canonical.
      std::uint64_t bits = 1, big = 0;
      for_each_lamport(w, [&](std::uint32_t v) {
        big |= v >> 6;
        bits |= std::uint64_t{1} << (v & 63);
      });
      if (big == 0 && gaps_canonical(bits)) return false;
    }
    std::uint32_t vals[5 * kMaxRobots + 2 * kMaxInFlight + 1];
    std::size_t nv = 0;
    vals[nv++] = 0;
    for_each_lamport(w, [&](std::uint32_t v) { vals[nv++] = v; });
    std::sort(vals, vals + nv);
    nv = static_cast<std::size_t>(std::unique(vals, vals + nv) - vals);
    // Fast path: already canonical (every gap 1 or 2 from 0).
    bool canonical = true;
    for (std::size_t k = 1; k < nv && canonical; ++k) canonical = vals[k] - vals[k - 1] <= 2;
    if (canonical) return false;
    std::uint32_t mapped[sizeof(vals) / sizeof(vals[0])];
    mapped[0] = 0;
    for (std::size_t k = 1; k < nv; ++k) mapped[k] = mapped[k - 1] + std::min<std::uint32_t>(vals[k] - vals[k - 1], 2);
    for_each_lamport(w, [&](std::uint32_t& v) {
      v = mapped[static_cast<std::size_t>(std::lower_bound(vals, vals + nv, v) - vals)];
    });
    return true;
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
    std::uint64_t key[kMaxInFlight][2];
    std::uint8_t idx[kMaxInFlight];
    std::uint64_t bad = 0;  // encode() reports it
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      pack_message(w.net[i], key[i], bad);
      idx[i] = static_cast<std::uint8_t>(i);
    }
    // Insertion sort: the network is small and usually nearly sorted.
    for (std::size_t i = 1; i < w.nmsg; ++i) {
      const std::uint8_t x = idx[i];
      std::size_t j = i;
      while (j > 0 && key_less(key[x], key[idx[j - 1]])) {
        idx[j] = idx[j - 1];
        --j;
      }
      idx[j] = x;
    }
    bool ordered = true;
    for (std::size_t i = 0; i < w.nmsg; ++i) ordered = ordered && idx[i] == i;
    bool duplicates = false;
    for (std::size_t i = 1; i < w.nmsg && !duplicates; ++i) duplicates = key_same_message(key[idx[i]], key[idx[i - 1]]);
    if (ordered && !duplicates) return;
    // Permute (and merge) through raw storage: default-constructing a World-sized array per step costs.
    alignas(InFlight) unsigned char raw[kMaxInFlight * sizeof(InFlight)];
    auto* tmp = reinterpret_cast<InFlight*>(raw);
    std::size_t out = 0;
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      const InFlight& f = w.net[idx[i]];
      if (out > 0 && key_same_message(key[idx[i]], key[idx[i - 1]])) {
        tmp[out - 1].count = static_cast<std::uint8_t>(tmp[out - 1].count + f.count);
        continue;
      }
      std::memcpy(static_cast<void*>(&tmp[out++]), &f, sizeof(InFlight));
    }
    std::memcpy(static_cast<void*>(w.net.data()), tmp, out * sizeof(InFlight));
    w.nmsg = static_cast<std::uint8_t>(out);
  }

  // ---- encoding ---------------------------------------------------------------------------------

  void pack_header(const World& w, BitWriter& bw) const {
    const Layout& L = lay_;
    for (RobotId r = 0; r < n_; ++r) bw.put(w.attempts_left[r], L.attempts);
    bw.put(w.drops_left, L.drops);
    bw.put(w.dups_left, L.dups);
    bw.put(w.crashes_left, L.crashes);
    bw.put(w.partitions_left, L.partitions);
    bw.put(w.nmsg, L.nmsg);
    bw.align();
  }
  void pack_node(const World& w, RobotId r, BitWriter& bw) const { pack_node(w.node[r], w.timer_rank[r], bw); }
  void pack_node(const NodeState& s, std::uint8_t timer_rank, BitWriter& bw) const {
    const Layout& L = lay_;
    const bool bounded = spec_.bounds.timing == TimingModel::bounded;
    std::uint64_t code = 0;
    if (s.deadline != kNever) {
      if (bounded) code = static_cast<std::uint64_t>(s.deadline / spec_.bounds.quantum_us + 1);
      else if (spec_.bounds.timing == TimingModel::ordered_timers) code = timer_rank;
      else code = 1;
    }
    bw.put(code, L.code);
    put_attempt(bw, s.attempt);
    put_attempt(bw, s.last_decided);
    bw.put(s.seq, L.seq);
    if (bounded) bw.put(s.rng, L.rng);
    bw.put(s.incarnation, L.inc);
    bw.put(s.acks, n_);
    bw.put(role_code(s.role, bw.bad), L.role);
    bw.put(role_code(s.role_before, bw.bad), L.role);
    bw.put(static_cast<std::uint8_t>(s.phase), 3);
    bw.put(s.resends, L.resends);
    bw.put(s.retries_left, L.retries);
    bw.put(s.flags, 3);
    bw.put(s.repairs, L.repairs);
    for (RobotId k = 0; k < n_; ++k) bw.put(role_code(s.plan[k], bw.bad), L.role);
    bw.align();
  }
  void pack_durable(const World& w, RobotId r, BitWriter& bw) const { pack_durable(w.durable[r], bw); }
  void pack_durable(const Durable& d, BitWriter& bw) const {
    bw.put(d.incarnation, lay_.inc);
    put_attempt(bw, d.promised);
    put_attempt(bw, d.last_decided);
    bw.put(d.last_committed ? 1 : 0, 1);
    bw.align();
  }

  // The record of a successor from its parent's record, in two halves. prepare_delta packs what changed
  // (the header, the stepping robot's records, the acted-on message, the new messages, sorted) and
  // gives the successor's fingerprint from the parent's by swapping the changed components' hashes;
  // assemble() then writes the record (copying the rest from the parent's, merging the network), which
  // the explorer does only for states it has not seen. Valid when nothing outside the actor and the
  // network changed (apply_encoded decides). Returns false when a new message is another copy of one
  // in flight (never expected: the caller then takes the full path, whose merge rule is the model's).
  bool prepare_delta(const World& parent, const RecordHashes& ph, const World& w,
                     const Action& a, RobotId actor, Delta& d, std::uint64_t& fp) const {
    const Layout& L = lay_;
    std::uint64_t bad = 0;
    {
      BitWriter hw{d.header};
      pack_header(w, hw);
      bad |= hw.bad;
    }
    std::uint64_t h = ph.total - ph.header + component_hash(d.header, L.header_words, kTagHeader);
    d.actor = actor;
    d.durable_too = w.crashes_left > 0;
    if (actor != kNoRobot) {
      BitWriter nw{d.node};
      pack_node(w, actor, nw);
      bad |= nw.bad;
      h += component_hash(d.node, L.node_words, kTagNode + actor) - ph.node[actor];
      if (d.durable_too) {
        BitWriter dw{d.durable};
        pack_durable(w, actor, dw);
        bad |= dw.bad;
        h += component_hash(d.durable, L.durable_words, kTagDurable + actor) - ph.durable[actor];
      }
    }
    const std::size_t base = parent.nmsg - (removes_message(ph, a) ? 1 : 0);
    const std::size_t nfresh = w.nmsg - base;
    if (nfresh > kMaxFresh) return false;
    std::uint64_t fresh[kMaxFresh][kMaxMsgWords];
    for (std::size_t k = base; k < w.nmsg; ++k) {
      fresh[k - base][1] = 0;
      pack_message(w.net[k], fresh[k - base], bad);
    }
    if (bad) throw std::logic_error("roleswap::model: a state field exceeds its encoded width (explorer bug)");
    if (!delta_messages(parent.nmsg, ph, a, fresh, nfresh, d, h)) return false;
    fp = h;
    return true;
  }

  // Whether the step takes the acted-on message's last copy off the network.
  bool removes_message(const RecordHashes& ph, const Action& a) const {
    return a.kind == ActionKind::deliver || a.kind == ActionKind::drop ? (ph.key[a.arg][0] & count_mask()) == 1 : false;
  }

  // The network half of prepare_delta: the acted-on message and the new ones (`fresh`, packed, in the
  // order they were sent; `fresh_links` and `fresh_hashes` their links and message_hash() if known),
  // into `d` and the fingerprint `h`. False when a new message is another copy of one in flight.
  bool delta_messages(std::size_t parent_nmsg, const RecordHashes& ph, const Action& a,
                      const std::uint64_t (*fresh)[kMaxMsgWords], std::size_t nfresh, Delta& d, std::uint64_t& h,
                      std::uint64_t gone = 0, bool resends_merged = false,
                      const std::uint8_t* fresh_links = nullptr, const std::uint64_t* fresh_hashes = nullptr) const {
    const Layout& L = lay_;
    const bool fifo = spec_.bounds.fifo;
    std::uint64_t bad = 0;
    d.parent_nmsg = static_cast<std::uint8_t>(parent_nmsg);
    d.on_message = a.kind == ActionKind::deliver || a.kind == ActionKind::drop || a.kind == ActionKind::duplicate;
    d.removed = false;
    d.arg = a.arg;
    std::size_t base = parent_nmsg;
    // The link position that a message removed from its link frees (FIFO: later ones move up).
    std::size_t removed_link = SIZE_MAX;
    if (d.on_message) {
      std::memcpy(d.changed, ph.key[a.arg], sizeof d.changed);
      const std::uint64_t c = d.changed[0] & count_mask();
      h -= ph.msg[a.arg];
      if (a.kind == ActionKind::duplicate || c > 1) {
        const std::uint64_t c2 = a.kind == ActionKind::duplicate ? c + 1 : c - 1;
        bad |= c2 >> L.count;
        d.changed[0] = (d.changed[0] & ~count_mask()) | c2;
        h += fifo ? at_position(message_hash(d.changed), ph.pos[a.arg]) : message_hash(d.changed);
      } else {
        d.removed = true;
        --base;
        if (fifo) {
          removed_link = ph.link[a.arg];
          for (std::size_t j = a.arg + 1; j < parent_nmsg && ph.link[j] == removed_link; ++j)
            h += at_position(ph.msg_base[j], ph.pos[j] - 1u) - ph.msg[j];
        }
      }
    }
    // collect_inert: messages that leave the network with the step (never with FIFO links).
    d.gone = 0;
    for (std::uint64_t g = gone; g != 0; g &= g - 1) {
      const auto j = static_cast<std::size_t>(__builtin_ctzll(g));
      if (d.on_message && j == a.arg) {  // the acted-on message's remaining copies
        if (d.removed) continue;
        h -= message_hash(d.changed);
        d.removed = true;
      } else {
        h -= ph.msg[j];
        d.gone |= std::uint64_t{1} << j;
      }
      --base;
    }
    if (nfresh > kMaxFresh) return false;
    d.nfresh = static_cast<std::uint8_t>(nfresh);
    d.nmsg = static_cast<std::uint8_t>(base + nfresh);
    std::uint8_t added[kMaxRobots * kMaxRobots];  // FIFO: new messages per link so far
    if (fifo)
      for (std::size_t k = 0; k < nfresh; ++k) added[fresh_links ? fresh_links[k] : link_of(fresh[k])] = 0;
    for (std::size_t k = 0; k < nfresh; ++k) {
      const std::uint64_t* key = fresh[k];
      if (fifo) {
        // Appended to its link, after every message already on it.
        const std::size_t link = fresh_links ? fresh_links[k] : link_of(key);
        const std::size_t pos = ph.on_link[link] - (link == removed_link ? 1 : 0) + added[link]++;
        h += at_position(fresh_hashes ? fresh_hashes[k] : message_hash(key), pos);
      } else {
        // Another copy of a message in flight: the full path merges them (never expected; a cached
        // step has left its re-sends out already, `resends_merged`).
        if (!resends_merged) {
          for (std::size_t j = 0; j < parent_nmsg; ++j) {
            if (d.on_message && j == a.arg) continue;
            if (key_same_message(key, ph.key[j])) return false;
          }
          if (d.on_message && !d.removed && key_same_message(key, d.changed)) return false;
        }
        h += fresh_hashes ? fresh_hashes[k] : message_hash(key);
      }
      // Insertion into the sorted new messages (FIFO: by link, arrival order kept).
      std::size_t j = k;
      while (j > 0 && (fifo ? link_less(key, d.fresh[j - 1]) : key_less(key, d.fresh[j - 1]))) {
        std::memcpy(d.fresh[j], d.fresh[j - 1], sizeof d.fresh[j]);
        --j;
      }
      if (!fifo && j > 0 && key_same_message(key, d.fresh[j - 1])) return false;
      if (!fifo && j + 1 < nfresh && j < k && key_same_message(key, d.fresh[j + 1])) return false;
      std::memcpy(d.fresh[j], key, sizeof d.fresh[j]);
    }
    if (bad) throw std::logic_error("roleswap::model: a state field exceeds its encoded width (explorer bug)");
    return true;
  }

  // The order of the network records: by content, or (FIFO) by link with arrival order kept.
  bool record_less(const std::uint64_t* a, const std::uint64_t* b) const {
    return spec_.bounds.fifo ? link_less(a, b) : key_less(a, b);
  }

  std::size_t assemble_delta(const std::uint8_t* prec, const Delta& d, std::uint8_t* out) const {
    const Layout& L = lay_;
    const std::size_t mw = L.msg_words;
    std::size_t at = 0;
    static_assert(kMaxHeaderWords == kMaxMsgWords);
    auto put = [&](const void* src, std::size_t words) {  // a header or a message record
      copy_words<kMaxMsgWords>(out + 8 * at, src, words);
      at += words;
    };
    put(d.header, L.header_words);
    const std::size_t nodes = n_ * L.node_words + (d.durable_too ? n_ * L.durable_words : 0);
    std::memcpy(out + 8 * at, prec + 8 * at, 8 * nodes);
    if (d.actor != kNoRobot) {
      copy_words<kMaxNodeWords>(out + 8 * (at + d.actor * L.node_words), d.node, L.node_words);
      if (d.durable_too)
        std::memcpy(out + 8 * (at + n_ * L.node_words + d.actor * L.durable_words), d.durable, 8 * L.durable_words);
    }
    at += nodes;
    // One merge of the parent's messages (sorted; the acted-on one changed or gone) with the new ones.
    const std::uint8_t* pm = prec + 8 * at;
    std::size_t f = 0;
    std::uint64_t old[kMaxMsgWords] = {0, 0};
    for (std::size_t j = 0; j < d.parent_nmsg; ++j) {
      if ((d.gone >> j) & 1) continue;
      if (d.on_message && j == d.arg) {
        if (d.removed) continue;
        std::memcpy(old, d.changed, sizeof old);
      } else {
        copy_words<kMaxMsgWords>(old, pm + 8 * mw * j, mw);
      }
      while (f < d.nfresh && record_less(d.fresh[f], old)) put(d.fresh[f++], mw);
      put(old, mw);
    }
    for (; f < d.nfresh; ++f) put(d.fresh[f], mw);
    return 8 * at;
  }

  std::size_t encode_plain(const World& w, std::uint8_t* out) const {
    const Layout& L = lay_;
    std::uint64_t words[kScratchWords];
    BitWriter bw{words};
    pack_header(w, bw);
    for (RobotId r = 0; r < n_; ++r) pack_node(w, r, bw);
    if (w.crashes_left > 0)
      for (RobotId r = 0; r < n_; ++r) pack_durable(w, r, bw);
    std::size_t at = bw.word;
    std::uint64_t bad = bw.bad;
    if (perms_.empty() || spec_.bounds.fifo) {
      for (std::size_t k = 0; k < w.nmsg; ++k) {
        pack_message(w.net[k], words + at, bad);
        at += L.msg_words;
      }
    } else {
      // A role permutation reorders the (content-sorted) network: sort the records here.
      std::uint64_t key[kMaxInFlight][2];
      std::uint8_t idx[kMaxInFlight];
      for (std::size_t k = 0; k < w.nmsg; ++k) {
        pack_message(w.net[k], key[k], bad);
        idx[k] = static_cast<std::uint8_t>(k);
      }
      std::sort(idx, idx + w.nmsg, [&](std::uint8_t a, std::uint8_t b) { return key_less(key[a], key[b]); });
      for (std::size_t k = 0; k < w.nmsg; ++k) {
        std::memcpy(words + at, key[idx[k]], 8 * L.msg_words);
        at += L.msg_words;
      }
    }
    if (bad) throw std::logic_error("roleswap::model: a state field exceeds its encoded width (explorer bug)");
    std::memcpy(out, words, 8 * at);
    return 8 * at;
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
  Layout lay_{};
  bool delta_ok_ = false;  ///< apply_encoded may build records from the parent's (see there)
  std::vector<std::array<RoleId, 256>> perms_;
};

}  // namespace roleswap::model
