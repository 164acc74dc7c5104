// The chaos fuzzer's engine: a scheduler. It runs a team of real nodes (or test mutants: any type
// with Node's interface) in simulated time over the fault model and chooses WHICH step happens WHEN
// (deliveries at the arrival times the fault model gives, timers at their deadlines on each robot's
// skewed clock, initiations at random times, crashes and restarts on the fault schedule). WHAT a step
// does is the explorer's own step code (model/step.hpp ProtocolStep, the code model::Cluster runs),
// and the properties are the explorer's (model/properties.hpp: S1 exclusive roles, S2 valid when
// quiet; S3 no stale message acted upon, judged in the step), checked after every step; in liveness
// mode also that every lock is released and every robot holds a role within a stated bound after the
// faults stop. The run is recorded as the explorer's steps (model::ActionKind: deliver / drop /
// duplicate / timer / initiate / crash); tests/fuzz/differential_test.cpp re-executes recorded runs
// through model::Cluster and checks that they are paths of the explorer with the same states and
// verdicts.
//
// A recorded run re-executes with replay(): the steps in order, in the explorer's untimed (async)
// semantics — a step that is not enabled is skipped — which is what delta debugging (shrink()) needs.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include "roleswap/fuzz/fault_model.hpp"
#include "roleswap/fuzz/fault_points.hpp"
#include "roleswap/model/properties.hpp"
#include "roleswap/model/step.hpp"
#include "roleswap/roleswap.hpp"
#include "roleswap/wire.hpp"

namespace roleswap::fuzz {

/// A recorded step is one of the explorer's actions: deliver / drop / duplicate / timer / initiate /
/// crash. (The fuzzer's partitions drop messages one by one; a partition step, the explorer's
/// isolation, only comes from the explorer's replay files; advance, bounded time, never.)
using model::ActionKind;
using model::StepEffects;

/// What a run broke: one of the explorer's safety properties (model::Property S1, S2, S3), or the
/// fuzzer's own liveness check.
enum class Violation : std::uint8_t { none, S1, S2, S3, liveness };
const char* to_string(Violation v);
/// The explorer's property a violation is (S1, S2, S3); liveness and none have none.
inline std::optional<model::Property> to_property(Violation v) {
  switch (v) {
    case Violation::S1: return model::Property::S1;
    case Violation::S2: return model::Property::S2;
    case Violation::S3: return model::Property::S3;
    default: return std::nullopt;
  }
}

struct Step {
  ActionKind kind = ActionKind::deliver;
  RobotId robot = kNoRobot;  ///< the robot whose code runs (deliver: the receiver)
  TimeUs at = 0;             ///< true (simulated) time
  TimeUs now = 0;            ///< the robot's local clock reading handed to the node
  Message msg{};             ///< deliver / drop / duplicate
  Assignment proposal{};     ///< initiate
  /// Fault points that misbehaved in this step: bit 16*site + k is the k-th evaluation of that site
  /// (first 16 per site). A replay answers the sites from these bits, so it does what the run did.
  std::uint32_t fault_hits = 0;
};

/// Fault points inside the core (fault_points.hpp; only in builds with ROLESWAP_FAULT_POINTS).
struct FaultPointOptions {
  double share = 0.0;  ///< [0, 1]: each site is switched on for a run with this probability
  double fire = 0.25;  ///< [0, 1]: an on site misbehaves at this share of its evaluations
};

struct SwapStats {
  std::uint64_t attempted = 0, committed = 0, aborted = 0, rolled_back = 0;
  double roleless_robot_seconds = 0;  ///< summed over robots (only counted when roles == robots)
};

/// PCT-style priority scheduling (Burckhardt et al., ASPLOS 2010, as in Coyote), in timed form: each
/// robot gets a random priority rank (0 = highest); a message for a robot of rank k arrives k slots
/// later than the fault model says, so high-priority robots run ahead; at `pct_depth - 1` random
/// change points in [0, pct_horizon) the robot with the highest priority drops to the lowest. The
/// orders of deliveries to different robots that PCT explores are what the mutants need.
struct Schedule {
  std::uint32_t pct_depth = 0;        ///< 0: off; d: d - 1 priority change points
  TimeUs pct_slot_us = 20'000;        ///< extra delay per rank
  TimeUs pct_horizon_us = kNever;     ///< change points fall in [0, min(horizon, run end))
};

/// The team after one event, as the engine judged it.
struct Checkpoint {
  std::size_t trace_length = 0;            ///< recorded steps so far (with RunOptions::record)
  const NodeState* node = nullptr;         ///< the robots' states, indexed by robot
  std::uint64_t in_flight = 0;             ///< messages the fault model still has to deliver
  bool exclusive = true;                   ///< S1 holds
  bool valid_when_quiet = true;            ///< S2 holds (true when not quiet)
  bool stale_acted = false;                ///< S3: this event acted on a stale message
};

struct RunOptions {
  TeamConfig team{};
  FaultConfig faults{};
  std::uint64_t seed = 1;
  TimeUs duration_us = 3'000'000;         ///< simulated time of one run (safety mode)
  TimeUs initiate_mean_us = 400'000;      ///< mean time between one robot's initiations
  std::uint16_t initiators = 0xFFFF;      ///< bit per robot: which robots initiate swaps
  bool liveness = false;                  ///< faults and initiations stop at faults_until; then the bound
  TimeUs liveness_bound_us = 0;           ///< 0: liveness_bound(team, faults)
  bool record = true;                     ///< keep the trace (needed for a replay file; off for speed,
                                          ///< then re-run a failing seed with it on: runs are deterministic)
  Schedule schedule{};
  FaultPointOptions fault_points{};
  /// Bit per Violation value: the properties checked (the explorer checks each on its own; a mutant
  /// test may want S1 where a disabled repair would trip S2 first).
  std::uint8_t check = 0xFF;
  /// Called after every event the engine executes (tests: tests/fuzz/differential_test.cpp compares
  /// each with model::Cluster). Empty: no call.
  std::function<void(const Checkpoint&)> observer{};
};


/// The time within which, once faults stop, every lock must be released and every robot hold a role
/// (hardened, roles == robots): two repair delays, then every retry of one attempt with its back-off,
/// resends and lock timeout, each message taking up to max_delay, doubled for contention between
/// concurrent repairs.
TimeUs liveness_bound(const TeamConfig& team, const FaultConfig& faults);

struct RunResult {
  Violation violation = Violation::none;
  std::string detail;
  std::uint64_t steps = 0;      ///< protocol steps: deliveries and timer firings
  std::uint64_t messages = 0;   ///< messages sent
  SwapStats swaps{};
  std::array<std::uint16_t, 8> coverage{};  ///< bit (message type) per node phase, from deliveries
  std::vector<Step> trace;
  std::array<std::uint64_t, kFaultSiteCount> fault_point_hits{};  ///< misbehaviours per site
  std::uint8_t fault_sites_on = 0;                                ///< bit per site switched on this run
  TimeUs end_us = 0;
  bool ok() const { return violation == Violation::none; }
};

/// (phase, message type) pairs that a delivery can exercise: 8 phases x 9 types.
inline constexpr std::size_t kCoveragePairs = 8 * 9;
inline std::size_t coverage_count(const std::array<std::uint16_t, 8>& c) {
  std::size_t n = 0;
  for (auto b : c) n += static_cast<std::size_t>(__builtin_popcount(b));
  return n;
}

struct ReplayResult {
  Violation violation = Violation::none;
  std::string detail;
  std::size_t violation_step = 0;  ///< index in `executed` of the step that broke the property
  std::vector<Step> executed;      ///< the steps that were enabled and ran
};

namespace detail {
inline std::uint64_t node_seed(std::uint64_t seed, RobotId r, unsigned incarnation) {
  return derive_seed(seed, 0x7000 + (std::uint64_t{incarnation} << 8) + r);
}

inline Assignment random_proposal(const TeamConfig& cfg, SplitMix64& rng) {
  std::array<RobotId, kMaxRobots> order{};
  for (RobotId r = 0; r < cfg.robots; ++r) order[r] = r;
  for (std::uint8_t i = cfg.robots; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  Assignment a;
  std::uint16_t pinned = 0;
  for (RoleId role = 0; role < cfg.roles; ++role)
    if (cfg.pinned_robot[role] != kNoRobot) {
      a[cfg.pinned_robot[role]] = role;
      pinned = static_cast<std::uint16_t>(pinned | (1u << cfg.pinned_robot[role]));
    }
  std::size_t next = 0;
  for (RoleId role = 0; role < cfg.roles; ++role) {
    if (cfg.pinned_robot[role] != kNoRobot) continue;
    while ((pinned >> order[next]) & 1u) ++next;
    a[order[next++]] = role;
  }
  return a;
}
}  // namespace detail

/// Answers fault points from a step's recorded bits (replays and shrinking).
struct RecordedPoints final : FaultPointDecider {
  std::uint32_t bits = 0;
  std::array<std::uint8_t, kFaultSiteCount> evals{};
  void begin(std::uint32_t b) {
    bits = b;
    evals = {};
  }
  bool hit(FaultSite s) override {
    const auto i = static_cast<std::size_t>(s);
    const unsigned k = evals[i]++;
    return k < 16 && ((bits >> (16 * i + k)) & 1u) != 0;
  }
};

template <class NodeT = Node>
class Engine {
 public:
  using Steps = model::ProtocolStep<NodeT>;  ///< what a step does (the explorer's step code)

  explicit Engine(RunOptions opt) : opt_(std::move(opt)), net_(opt_.faults, opt_.faults.seed) { finish_options(); }

  /// Prepares another run, keeping the allocations of the last one (the CLI runs thousands).
  void reset(RunOptions opt) {
    opt_ = std::move(opt);
    net_ = FaultyNetwork(opt_.faults, opt_.faults.seed);
    finish_options();
  }

  RunResult run() {
    clear();
    const TeamConfig& cfg = opt_.team;
    n_ = cfg.robots;
    SplitMix64 rng(derive_seed(opt_.seed, 0xE1));
    for (RobotId r = 0; r < n_; ++r) {
      const NodeT fresh(cfg, r, detail::node_seed(opt_.seed, r, 0));
      node_[r] = fresh.state();
      durable_[r] = fresh.durable();
      const TimeUs first = exponential_us(rng, static_cast<double>(opt_.initiate_mean_us));
      if ((opt_.initiators >> r) & 1u) push(first, Ev::initiate, r, 0);
      view_in(r);
    }
    const TimeUs stop_faults = opt_.liveness ? opt_.faults.faults_until_us : kNever;
    const TimeUs end = opt_.liveness ? stop_faults + opt_.liveness_bound_us : opt_.duration_us;
    start_priorities(end);
    start_fault_points();
    FaultPointScope scope(decider_.sites_on ? &decider_ : nullptr);
    for (const FaultEvent& e : net_.events(-1, end)) {
      if (e.kind == FaultEvent::Kind::crash) push(e.at, Ev::crash, e.robot, 0);
      if (e.kind == FaultEvent::Kind::restart) push(e.at, Ev::restart, e.robot, 0);
    }
    TimeUs now = 0;
    StepEffects& eff = eff_;
    const bool count_roleless = cfg.roles == cfg.robots;  // role-less time means something only then
    while (!heap_.empty() && res_.ok()) {
      if (heap_.front().at > end) break;
      const TimeUs at = heap_.front().at;
      const std::uint32_t slot = pop();
      const Ev& ev = pool_[slot];
      if (count_roleless) res_.swaps.roleless_robot_seconds += static_cast<double>(roleless_) * static_cast<double>(at - now) * 1e-6;
      now = at;
      const RobotId r = ev.robot;
      eff.clear();
      decider_.begin();
      // Which step happens now is decided above (the heap); what it does is ProtocolStep's.
      switch (ev.kind) {
        case Ev::deliver: {
          --in_flight_;
          if (down_[r]) {  // the fault model drops these at send time; belt and braces
            record({ActionKind::drop, r, now, 0, ev.msg, {}});
            break;
          }
          const TimeUs t = local(r, now);
          const Message m = ev.msg;
          const Phase before = node_[r].phase;
          Steps::deliver(cfg, node_.data(), durable_.data(), m, t, eff);
          ++res_.steps;
          res_.coverage[static_cast<std::size_t>(before) & 7] |= static_cast<std::uint16_t>(1u << ((static_cast<unsigned>(m.type) - 1) & 15));
          record({ActionKind::deliver, r, now, t, m, {}});
          if (eff.stale_acted) fail(Violation::S3, "robot " + std::to_string(r) + " acted on a stale " + to_string(m.type));
          absorb(r, eff.out, now);
          break;
        }
        case Ev::early_timer: {
          // A chance for the timer_early site: tick before the deadline; the node ignores it unless
          // the site misbehaves.
          if (down_[r] || ev.gen != timer_gen_[r]) break;
          const TimeUs t = local(r, now);
          if (t >= node_[r].deadline) break;
          Steps::timer(cfg, node_.data(), durable_.data(), r, t, eff);
          if (decider_.bits == 0) break;
          ++res_.steps;
          record({ActionKind::timer, r, now, t, {}, {}});
          absorb(r, eff.out, now);
          break;
        }
        case Ev::timer: {
          if (down_[r] || ev.gen != timer_gen_[r]) break;
          const TimeUs t = std::max(local(r, now), node_[r].deadline);
          Steps::timer(cfg, node_.data(), durable_.data(), r, t, eff);
          ++res_.steps;
          record({ActionKind::timer, r, now, t, {}, {}});
          absorb(r, eff.out, now);
          break;
        }
        case Ev::initiate: {
          if (now >= stop_faults) break;  // liveness: no new swaps once the faults stop
          push(now + 1 + exponential_us(rng, static_cast<double>(opt_.initiate_mean_us)), Ev::initiate, r, 0);
          if (down_[r] || node_[r].phase != Phase::idle) break;
          const Assignment p = detail::random_proposal(cfg, rng);
          const TimeUs t = local(r, now);
          if (Steps::initiate(cfg, node_.data(), durable_.data(), r, p, t, eff) != Reject::none) break;
          record({ActionKind::initiate, r, now, t, {}, p});
          absorb(r, eff.out, now);
          break;
        }
        case Ev::crash: {
          const TimeUs t = local(r, now);
          ++incarnations_[r];
          Steps::crash(cfg, node_.data(), durable_.data(), r, detail::node_seed(opt_.seed, r, incarnations_[r]), t, eff);
          down_[r] = true;
          ++timer_gen_[r];
          scheduled_deadline_[r] = kNever;
          record({ActionKind::crash, r, now, t, {}, {}});
          break;
        }
        case Ev::restart:
          down_[r] = false;
          schedule_timer(r, now);
          break;
      }
      release(slot);
      // Only robot r's code ran: update its part of the team view, then check the team in O(1).
      view_out(r);
      view_in(r);
      if (res_.ok()) check_safety();
      if (opt_.observer) observe(eff);
    }
    const TimeUs last = std::max(now, end);
    if (count_roleless) res_.swaps.roleless_robot_seconds += static_cast<double>(roleless_) * static_cast<double>(last - now) * 1e-6;
    res_.end_us = last;
    if (res_.ok() && opt_.liveness) check_liveness();
    res_.messages = messages_;
    return std::move(res_);
  }
  /// Re-executes steps in the explorer's async semantics (a step not enabled is skipped), running
  /// each through the shared step code and checking S1, S2 and S3 after each. Stops at the first
  /// violation.
  static ReplayResult replay(const TeamConfig& cfg, std::uint64_t seed, const std::vector<Step>& steps,
                             std::uint8_t check = 0xFF) {
    auto on = [check](Violation v) { return ((check >> static_cast<unsigned>(v)) & 1u) != 0; };
    RecordedPoints points;
    FaultPointScope scope(&points);
    ReplayResult rr;
    std::array<NodeState, kMaxRobots> node{};
    std::array<Durable, kMaxRobots> durable{};
    std::array<unsigned, kMaxRobots> incarnation{};
    std::array<TimeUs, kMaxRobots> last{};
    for (RobotId r = 0; r < cfg.robots; ++r) {
      const NodeT fresh(cfg, r, detail::node_seed(seed, r, 0));
      node[r] = fresh.state();
      durable[r] = fresh.durable();
      last[r] = INT64_MIN;
    }
    std::vector<Message> net;
    // A step names its message by content; when that exact message is not in flight (an earlier
    // step was removed by shrinking, so attempt numbers or plans moved), the oldest in-flight message
    // of the same type on the same link stands in, and the executed step records it as it is.
    auto find = [&](Message& m) {
      for (std::size_t i = 0; i < net.size(); ++i)
        if (net[i] == m) return static_cast<long>(i);
      for (std::size_t i = 0; i < net.size(); ++i)
        if (net[i].type == m.type && net[i].from == m.from && net[i].to == m.to) {
          m = net[i];
          return static_cast<long>(i);
        }
      return -1L;
    };
    StepEffects eff;
    for (const Step& s0 : steps) {
      Step s = s0;
      if (s.robot >= cfg.robots) continue;
      const RobotId r = s.robot;
      s.now = std::max(s.now, last[r]);
      eff.clear();
      points.begin(s.fault_hits);
      switch (s.kind) {
        case ActionKind::deliver: {
          const long i = find(s.msg);
          if (i < 0 || s.msg.to != r) continue;
          net.erase(net.begin() + i);
          Steps::deliver(cfg, node.data(), durable.data(), s.msg, s.now, eff);
          break;
        }
        case ActionKind::drop: {
          const long i = find(s.msg);
          if (i < 0) continue;
          net.erase(net.begin() + i);
          break;
        }
        case ActionKind::duplicate:
          if (find(s.msg) < 0) continue;
          net.push_back(s.msg);
          break;
        case ActionKind::timer:
          if (node[r].deadline == kNever) continue;
          s.now = std::max(s.now, node[r].deadline);
          Steps::timer(cfg, node.data(), durable.data(), r, s.now, eff);
          break;
        case ActionKind::initiate:
          if (Steps::initiate(cfg, node.data(), durable.data(), r, s.proposal, s.now, eff) != Reject::none) continue;
          break;
        case ActionKind::crash:
          ++incarnation[r];
          Steps::crash(cfg, node.data(), durable.data(), r, detail::node_seed(seed, r, incarnation[r]), s.now, eff);
          break;
        case ActionKind::partition:  // the explorer's isolation: every message to or from r is lost
          std::erase_if(net, [r](const Message& m) { return m.from == r || m.to == r; });
          break;
        case ActionKind::advance: continue;  // bounded time has no meaning here
      }
      last[r] = s.now;
      net.insert(net.end(), eff.out.messages.begin(), eff.out.messages.end());
      rr.executed.push_back(s);
      Assignment h;
      bool quiet = net.empty();
      bool pending = false;
      for (RobotId k = 0; k < cfg.robots; ++k) {
        h[k] = node[k].role;
        quiet = quiet && !model::in_attempt(node[k]);
        pending = pending || model::repair_pending(node[k]);
      }
      Violation v = Violation::none;
      if (eff.stale_acted && on(Violation::S3)) v = Violation::S3;
      else if (!model::exclusive_roles(cfg, h) && on(Violation::S1)) v = Violation::S1;
      else if (quiet && !model::valid_assignment(cfg, h, pending) && on(Violation::S2)) v = Violation::S2;
      if (v != Violation::none) {
        rr.violation = v;
        rr.violation_step = rr.executed.size() - 1;
        rr.detail = describe_holdings(cfg, h);
        return rr;
      }
    }
    return rr;
  }

  static std::string describe_holdings(const TeamConfig& cfg, const Assignment& h) {
    std::string s = "holdings [";
    for (RobotId r = 0; r < cfg.robots; ++r) {
      if (r) s += " ";
      s += h[r] == kNoRole ? std::string("-") : std::to_string(h[r]);
    }
    return s + "]: " + to_string(check_assignment(cfg, h, false));
  }

  const RunOptions& options() const { return opt_; }

 private:
  // Events live in a pool; the heap orders compact (time, key) pairs, key = (order << 24) | slot, so
  // that ties break by push order (determinism) and sifting moves 16 bytes, not whole messages.
  struct Ev {
    enum Kind : std::uint8_t { deliver, timer, early_timer, initiate, crash, restart };
    Kind kind = deliver;
    RobotId robot = 0;
    std::uint32_t gen = 0;
    Message msg{};
  };
  struct HeapItem {
    TimeUs at;
    std::uint64_t key;
    bool operator<(const HeapItem& o) const { return at != o.at ? at < o.at : key < o.key; }
  };
  static constexpr std::uint64_t kSlotBits = 24;

  void finish_options() {
    if (!opt_.liveness || opt_.liveness_bound_us != 0) return;
    FaultConfig f = opt_.faults;  // priority delays lengthen every hop
    if (opt_.schedule.pct_depth > 0) f.max_delay_us += static_cast<TimeUs>(opt_.team.robots - 1) * opt_.schedule.pct_slot_us;
    opt_.liveness_bound_us = liveness_bound(opt_.team, f);
  }

  void clear() {
    node_ = {};
    durable_ = {};
    incarnations_ = {};
    down_ = {};
    timer_gen_ = {};
    scheduled_deadline_ = filled_never();
    last_local_ = filled_min();
    heap_.clear();
    pool_.clear();
    free_.clear();
    order_ = 0;
    in_flight_ = 0;
    messages_ = 0;
    holders_ = {};
    view_ = {};
    doubled_ = bad_ = held_ = busy_ = retry_ = roleless_ = 0;
    priority_ = {};
    change_points_.clear();
    next_change_ = 0;
    res_ = RunResult{};
  }

  std::uint32_t allocate() {
    if (!free_.empty()) {
      const std::uint32_t s = free_.back();
      free_.pop_back();
      return s;
    }
    pool_.emplace_back();
    return static_cast<std::uint32_t>(pool_.size() - 1);
  }
  void release(std::uint32_t slot) { free_.push_back(slot); }

  Ev& push(TimeUs at, typename Ev::Kind kind, RobotId robot, std::uint32_t gen) {
    const std::uint32_t slot = allocate();
    Ev& e = pool_[slot];
    e.kind = kind;
    e.robot = robot;
    e.gen = gen;
    heap_.push_back({at, (order_++ << kSlotBits) | slot});
    std::size_t i = heap_.size() - 1;
    const HeapItem item = heap_[i];
    while (i > 0) {
      const std::size_t parent = (i - 1) / 2;
      if (!(item < heap_[parent])) break;
      heap_[i] = heap_[parent];
      i = parent;
    }
    heap_[i] = item;
    return e;
  }
  std::uint32_t pop() {
    const auto slot = static_cast<std::uint32_t>(heap_.front().key & ((1u << kSlotBits) - 1));
    const HeapItem item = heap_.back();
    heap_.pop_back();
    const std::size_t n = heap_.size();
    if (n == 0) return slot;
    std::size_t i = 0;
    for (;;) {
      std::size_t child = 2 * i + 1;
      if (child >= n) break;
      if (child + 1 < n && heap_[child + 1] < heap_[child]) ++child;
      if (!(heap_[child] < item)) break;
      heap_[i] = heap_[child];
      i = child;
    }
    heap_[i] = item;
    return slot;
  }

  const NodeState& state(RobotId r) const { return node_[r]; }
  TimeUs local(RobotId r, TimeUs t) {
    TimeUs l = net_.local_time(r, t);
    if (l < last_local_[r]) l = last_local_[r];
    last_local_[r] = l;
    return l;
  }
  void record(Step s) {
    if (!opt_.record) return;
    if (s.kind == ActionKind::deliver || s.kind == ActionKind::timer || s.kind == ActionKind::initiate) s.fault_hits = decider_.bits;
    res_.trace.push_back(s);
  }
  bool checking(Violation v) const { return (opt_.check >> static_cast<unsigned>(v)) & 1u; }
  void fail(Violation v, std::string why) {
    if (!res_.ok() || !checking(v)) return;
    res_.violation = v;
    res_.detail = std::move(why);
  }

  void schedule_timer(RobotId r, TimeUs now) {
    const TimeUs d = state(r).deadline;
    if (d == scheduled_deadline_[r] && !down_[r]) return;
    ++timer_gen_[r];
    scheduled_deadline_[r] = d;
    if (d == kNever || down_[r]) return;
    const TimeUs at = std::max(now, net_.true_time(r, d));
    push(at, Ev::timer, r, timer_gen_[r]);
    if (decider_.on(FaultSite::timer_early) && at > now + 1)
      push(now + 1 + static_cast<TimeUs>(decider_.rng.below(static_cast<std::uint64_t>(at - now - 1))), Ev::early_timer, r,
           timer_gen_[r]);
  }

  // ---- fault points ------------------------------------------------------------------------------
  /// The run's decider: which sites are on (drawn per run), then a draw per evaluation of an on site.
  struct RunPoints final : FaultPointDecider {
    SplitMix64 rng{0};
    std::uint8_t sites_on = 0;
    double fire = 0;
    std::uint32_t bits = 0;
    std::array<std::uint8_t, kFaultSiteCount> evals{};
    std::array<std::uint64_t, kFaultSiteCount>* hits = nullptr;
    bool on(FaultSite s) const { return (sites_on >> static_cast<unsigned>(s)) & 1u; }
    void begin() {
      bits = 0;
      evals = {};
    }
    bool hit(FaultSite s) override {
      if (!on(s)) return false;
      const auto i = static_cast<std::size_t>(s);
      const unsigned k = evals[i]++;
      if (rng.unit() >= fire || k >= 16) return false;
      bits |= 1u << (16 * i + k);
      ++(*hits)[i];
      return true;
    }
  };
  void start_fault_points() {
    decider_ = RunPoints{};
    decider_.hits = &res_.fault_point_hits;
    if (opt_.fault_points.share <= 0) return;
    decider_.rng = SplitMix64(derive_seed(opt_.seed, 0xB0661F));
    decider_.fire = opt_.fault_points.fire;
    for (std::uint8_t i = 0; i < kFaultSiteCount; ++i)
      if (decider_.rng.unit() < opt_.fault_points.share) decider_.sites_on = static_cast<std::uint8_t>(decider_.sites_on | (1u << i));
    res_.fault_sites_on = decider_.sites_on;
  }

  // ---- PCT-style priorities (see Schedule) --------------------------------------------------------
  void start_priorities(TimeUs end) {
    if (opt_.schedule.pct_depth == 0) return;
    SplitMix64 rng(derive_seed(opt_.seed, 0x9C7));
    std::array<RobotId, kMaxRobots> order{};
    for (RobotId r = 0; r < n_; ++r) order[r] = r;
    for (std::uint8_t i = n_; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
    for (std::uint8_t rank = 0; rank < n_; ++rank) priority_[order[rank]] = rank;  // 0 = highest
    const TimeUs span = std::max<TimeUs>(1, std::min(end, opt_.schedule.pct_horizon_us));
    for (std::uint32_t k = 1; k < opt_.schedule.pct_depth; ++k)
      change_points_.push_back(static_cast<TimeUs>(rng.below(static_cast<std::uint64_t>(span))));
    std::sort(change_points_.begin(), change_points_.end());
  }
  /// The extra delay PCT adds to a message for `to`: its priority rank times the slot. At each change
  /// point the robot with the highest priority drops to the lowest.
  TimeUs priority_delay(RobotId to, TimeUs now) {
    if (opt_.schedule.pct_depth == 0) return 0;
    while (next_change_ < change_points_.size() && change_points_[next_change_] <= now) {
      ++next_change_;
      for (RobotId r = 0; r < n_; ++r) {
        if (priority_[r] == 0) priority_[r] = static_cast<std::uint8_t>(n_ - 1);
        else --priority_[r];
      }
    }
    return static_cast<TimeUs>(priority_[to]) * opt_.schedule.pct_slot_us;
  }

  // After a step (ProtocolStep ran the code and persisted): count the swap events, hand the output
  // to the fault model, and (re)schedule the robot's timer.
  void absorb(RobotId r, const Output& out, TimeUs now) {
    for (const Event& e : out.events) {
      switch (e.kind) {
        case EventKind::swap_started: ++res_.swaps.attempted; break;
        case EventKind::swap_committed: ++res_.swaps.committed; break;
        case EventKind::swap_aborted: ++res_.swaps.aborted; break;
        case EventKind::swap_rolled_back: ++res_.swaps.rolled_back; break;
        default: break;
      }
    }
    for (const Message& m : out.messages) {
      ++messages_;
      const SendVerdict v = net_.send(r, m.to, now, kWireSize);
      if (!v.delivered()) {
        record({ActionKind::drop, m.to, now, 0, m, {}});
        continue;
      }
      const TimeUs extra = priority_delay(m.to, now);
      for (std::uint8_t k = 0; k < v.copies; ++k) {
        if (k > 0) record({ActionKind::duplicate, m.to, now, 0, m, {}});
        push(v.arrival[k] + extra, Ev::deliver, m.to, 0).msg = m;
        ++in_flight_;
      }
    }
    schedule_timer(r, now);
  }

  // ---- the team view, kept incrementally (one robot changes per step) ------------------------------
  struct View {
    RoleId role = kNoRole;
    bool busy = false;   ///< in an attempt (not idle, not in back-off)
    bool retry = false;  ///< model::repair_pending
  };
  bool breaks_pin_or_range(RobotId r, RoleId role) const {
    if (role == kNoRole) return false;
    if (role >= opt_.team.roles) return true;
    return opt_.team.pinned_robot[role] != kNoRobot && opt_.team.pinned_robot[role] != r;
  }
  void view_out(RobotId r) {
    const View& v = view_[r];
    if (v.role != kNoRole) {
      if (--holders_[v.role] == 1) --doubled_;
      if (holders_[v.role] == 0) --held_;
    } else {
      --roleless_;
    }
    if (breaks_pin_or_range(r, v.role)) --bad_;
    busy_ -= v.busy;
    retry_ -= v.retry;
  }
  void view_in(RobotId r) {
    const NodeState& s = state(r);
    View& v = view_[r];
    v.role = s.role;
    v.busy = model::in_attempt(s);
    v.retry = model::repair_pending(s);
    if (v.role != kNoRole) {
      if (holders_[v.role]++ == 1) ++doubled_;
      if (holders_[v.role] == 1) ++held_;
    } else {
      ++roleless_;
    }
    if (breaks_pin_or_range(r, v.role)) ++bad_;
    busy_ += v.busy;
    retry_ += v.retry;
  }
  Assignment holdings() const {
    Assignment h;
    for (RobotId r = 0; r < n_; ++r) h[r] = state(r).role;
    return h;
  }

  // S1 and S2 are model/properties.hpp's definitions; the counters only say when they need asking
  // (exactly: no role held twice or out of place means exclusive; all roles held as well means a
  // complete valid assignment).
  bool exclusive_now() const {
    return (doubled_ == 0 && bad_ == 0) || model::exclusive_roles(opt_.team, holdings());
  }
  bool valid_when_quiet_now() const {
    if (in_flight_ != 0 || busy_ != 0) return true;  // not quiet
    if (doubled_ == 0 && bad_ == 0 && held_ == opt_.team.roles) return true;
    return model::valid_assignment(opt_.team, holdings(), retry_ > 0);
  }
  void check_safety() {
    const TeamConfig& cfg = opt_.team;
    if (!exclusive_now()) return fail(Violation::S1, describe_holdings(cfg, holdings()));
    if (!valid_when_quiet_now()) return fail(Violation::S2, describe_holdings(cfg, holdings()));
  }
  void observe(const StepEffects& eff) {
    Checkpoint c;
    c.trace_length = res_.trace.size();
    c.node = node_.data();
    c.in_flight = in_flight_;
    c.exclusive = exclusive_now();
    c.valid_when_quiet = valid_when_quiet_now();
    c.stale_acted = eff.stale_acted;
    opt_.observer(c);
  }

  void check_liveness() {
    const TeamConfig& cfg = opt_.team;
    for (RobotId r = 0; r < n_; ++r) {
      const NodeState& s = state(r);
      if (s.phase != Phase::idle)
        return fail(Violation::liveness, "robot " + std::to_string(r) + " still " + to_string(s.phase) + " " +
                                             std::to_string(opt_.liveness_bound_us) + " us after the faults stopped");
      if (cfg.variant == Variant::hardened && cfg.roles == cfg.robots && s.role == kNoRole)
        return fail(Violation::liveness, "robot " + std::to_string(r) + " holds no role " +
                                             std::to_string(opt_.liveness_bound_us) + " us after the faults stopped");
    }
  }

  RunOptions opt_;
  FaultyNetwork net_;
  std::uint8_t n_ = 0;
  std::array<NodeState, kMaxRobots> node_{};
  StepEffects eff_{};
  std::array<Durable, kMaxRobots> durable_{};
  std::array<unsigned, kMaxRobots> incarnations_{};
  std::array<bool, kMaxRobots> down_{};
  std::array<std::uint32_t, kMaxRobots> timer_gen_{};
  std::array<TimeUs, kMaxRobots> scheduled_deadline_ = filled_never();
  std::array<TimeUs, kMaxRobots> last_local_ = filled_min();
  std::vector<HeapItem> heap_;
  std::vector<Ev> pool_;
  std::vector<std::uint32_t> free_;
  std::uint64_t order_ = 0;
  std::uint64_t in_flight_ = 0;
  std::uint64_t messages_ = 0;
  std::array<std::uint8_t, 256> holders_{};  ///< robots holding each role (indexed by RoleId)
  std::array<View, kMaxRobots> view_{};
  int doubled_ = 0, bad_ = 0, held_ = 0, busy_ = 0, retry_ = 0, roleless_ = 0;
  std::array<std::uint8_t, kMaxRobots> priority_{};
  std::vector<TimeUs> change_points_;
  std::size_t next_change_ = 0;
  RunPoints decider_{};
  RunResult res_{};

  static std::array<TimeUs, kMaxRobots> filled_never() {
    std::array<TimeUs, kMaxRobots> a{};
    a.fill(kNever);
    return a;
  }
  static std::array<TimeUs, kMaxRobots> filled_min() {
    std::array<TimeUs, kMaxRobots> a{};
    a.fill(INT64_MIN);
    return a;
  }
};
/// Delta debugging (Zeller's ddmin) of a failing trace: the fewest steps whose replay still breaks
/// the same property. `max_replays` bounds the work.
template <class NodeT = Node>
std::vector<Step> shrink(const TeamConfig& cfg, std::uint64_t seed, std::vector<Step> steps, Violation target,
                         std::size_t max_replays = 20000, std::uint8_t check = 0xFF) {
  auto fails = [&](const std::vector<Step>& s, std::vector<Step>* executed) {
    const ReplayResult r = Engine<NodeT>::replay(cfg, seed, s, check);
    if (r.violation != target) return false;
    if (executed) executed->assign(r.executed.begin(), r.executed.begin() + static_cast<long>(r.violation_step) + 1);
    return true;
  };
  std::vector<Step> best;
  if (!fails(steps, &best)) return steps;  // does not reproduce in async replay: leave it whole
  std::size_t replays = 1;
  std::size_t chunks = 2;
  while (best.size() >= 2 && replays < max_replays) {
    const std::size_t size = best.size();
    const std::size_t chunk = (size + chunks - 1) / chunks;
    bool reduced = false;
    for (std::size_t start = 0; start < size && replays < max_replays; start += chunk) {
      std::vector<Step> candidate(best.begin(), best.begin() + static_cast<long>(start));
      candidate.insert(candidate.end(), best.begin() + static_cast<long>(std::min(size, start + chunk)), best.end());
      ++replays;
      std::vector<Step> executed;
      if (fails(candidate, &executed)) {
        best = std::move(executed);
        chunks = std::max<std::size_t>(chunks - 1, 2);
        reduced = true;
        break;
      }
    }
    if (!reduced) {
      if (chunk == 1) break;
      chunks = std::min(size, chunks * 2);
    }
  }
  return best;
}

}  // namespace roleswap::fuzz
