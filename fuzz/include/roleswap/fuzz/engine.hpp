// The chaos fuzzer's engine: runs a team of real nodes (or test mutants: any type with Node's
// interface) in simulated time over the fault model, chooses WHICH step happens WHEN (deliveries at
// the arrival times the fault model gives, timers at their deadlines on each robot's skewed clock,
// initiations at random times, crashes and restarts on the fault schedule), records the run as the
// explorer's steps (deliver / drop / duplicate / timer / initiate / crash) and checks the explorer's
// safety properties after every step: S1 exclusive roles, S2 valid when quiet, S3 no stale message
// acted upon; and, in liveness mode, that every lock is released and every robot holds a role within
// a stated bound after the faults stop.
//
// A recorded run re-executes with replay(): the steps in order, in the explorer's untimed (async)
// semantics — a step that is not enabled is skipped — which is what delta debugging (shrink()) needs.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <queue>
#include <string>
#include <vector>

#include "roleswap/fuzz/fault_model.hpp"
#include "roleswap/roleswap.hpp"
#include "roleswap/wire.hpp"

namespace roleswap::fuzz {

/// The explorer's step kinds (roleswap::model::ActionKind; same names in the replay format).
enum class StepKind : std::uint8_t { deliver, drop, duplicate, timer, initiate, crash };
const char* to_string(StepKind k);

/// The explorer's properties (roleswap::model::Property names) plus the fuzzer's liveness check.
enum class Violation : std::uint8_t { none, S1, S2, S3, liveness };
const char* to_string(Violation v);

struct Step {
  StepKind kind = StepKind::deliver;
  RobotId robot = kNoRobot;  ///< the robot whose code runs (deliver: the receiver)
  TimeUs at = 0;             ///< true (simulated) time
  TimeUs now = 0;            ///< the robot's local clock reading handed to the node
  Message msg{};             ///< deliver / drop / duplicate
  Assignment proposal{};     ///< initiate
};

struct SwapStats {
  std::uint64_t attempted = 0, committed = 0, aborted = 0, rolled_back = 0;
  double roleless_robot_seconds = 0;  ///< summed over robots (only counted when roles == robots)
};

struct RunOptions {
  TeamConfig team{};
  FaultConfig faults{};
  std::uint64_t seed = 1;
  TimeUs duration_us = 3'000'000;         ///< simulated time of one run (safety mode)
  TimeUs initiate_mean_us = 400'000;      ///< mean time between one robot's initiations
  bool liveness = false;                  ///< faults and initiations stop at faults_until; then the bound
  TimeUs liveness_bound_us = 0;           ///< 0: liveness_bound(team, faults)
  bool record = true;                     ///< keep the trace (needed for a replay file)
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

/// Shared checks: S1 on holdings, S2 when quiet, S3 staleness (the explorer's definitions).
inline bool exclusive(const TeamConfig& cfg, const Assignment& holdings) {
  return check_assignment(cfg, holdings, false) == AssignmentError::ok;
}

// S3 as the explorer judges it (model/cluster.hpp judge_staleness).
inline bool stale_acted(const TeamConfig& cfg, const NodeState& before, const Message& m, const NodeState& after,
                        const Output& out) {
  const bool hardened = cfg.variant == Variant::hardened;
  bool stale = false;
  if (m.type == MsgType::lock) {
    const bool has_accepted = before.attempt.valid() && (hardened || before.attempt.initiator != before.self);
    stale = has_accepted && !(before.attempt < m.attempt) && !(before.attempt == m.attempt);
    if (before.attempt == m.attempt) stale = true;
  } else {
    stale = !(m.attempt == before.attempt);
  }
  if (!stale) return false;
  NodeState expect = before;
  expect.seq = after.seq;
  bool acted = !(expect == after);
  for (const Event& e : out.events)
    if (e.kind != EventKind::message_rejected) acted = true;
  for (const Message& r : out.messages)
    if (r.to != m.from || !(r.attempt == m.attempt)) acted = true;
  return acted;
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

template <class NodeT = Node>
class Engine {
 public:
  explicit Engine(RunOptions opt) : opt_(std::move(opt)), net_(opt_.faults, opt_.faults.seed) {
    if (opt_.liveness && opt_.liveness_bound_us == 0) opt_.liveness_bound_us = liveness_bound(opt_.team, opt_.faults);
  }

  RunResult run() {
    const TeamConfig& cfg = opt_.team;
    n_ = cfg.robots;
    SplitMix64 rng(derive_seed(opt_.seed, 0xE1));
    for (RobotId r = 0; r < n_; ++r) {
      nodes_.emplace_back(cfg, r, detail::node_seed(opt_.seed, r, 0));
      durable_[r] = nodes_[r].durable();
      push({exponential_us(rng, static_cast<double>(opt_.initiate_mean_us)), Ev::initiate, r, 0, {}});
    }
    const TimeUs stop_faults = opt_.liveness ? opt_.faults.faults_until_us : kNever;
    const TimeUs end = opt_.liveness ? stop_faults + opt_.liveness_bound_us : opt_.duration_us;
    for (const FaultEvent& e : net_.events(-1, end)) {
      if (e.kind == FaultEvent::Kind::crash) push({e.at, Ev::crash, e.robot, 0, {}});
      if (e.kind == FaultEvent::Kind::restart) push({e.at, Ev::restart, e.robot, 0, {}});
    }
    TimeUs now = 0;
    while (!heap_.empty() && res_.ok()) {
      const Ev ev = heap_.top();
      if (ev.at > end) break;
      heap_.pop();
      account_roleless(now, ev.at);
      now = ev.at;
      const RobotId r = ev.robot;
      switch (ev.kind) {
        case Ev::deliver: {
          --in_flight_;
          if (down_[r]) {  // the fault model drops these at send time; belt and braces
            record({StepKind::drop, r, now, 0, ev.msg, {}});
            break;
          }
          const TimeUs t = local(r, now);
          const NodeState before = state(r);
          Output out;
          nodes_[r].receive(ev.msg, t, out);
          ++res_.steps;
          res_.coverage[static_cast<std::size_t>(before.phase) & 7] |= static_cast<std::uint16_t>(1u << (static_cast<unsigned>(ev.msg.type) - 1));
          record({StepKind::deliver, r, now, t, ev.msg, {}});
          if (detail::stale_acted(cfg, before, ev.msg, state(r), out)) fail(Violation::S3, "robot " + std::to_string(r) + " acted on a stale " + to_string(ev.msg.type));
          absorb(r, out, now);
          break;
        }
        case Ev::timer: {
          if (down_[r] || ev.gen != timer_gen_[r]) break;
          const TimeUs t = std::max(local(r, now), state(r).deadline);
          Output out;
          nodes_[r].tick(t, out);
          ++res_.steps;
          record({StepKind::timer, r, now, t, {}, {}});
          absorb(r, out, now);
          break;
        }
        case Ev::initiate: {
          if (now >= stop_faults) break;  // liveness: no new swaps once the faults stop
          push({now + 1 + exponential_us(rng, static_cast<double>(opt_.initiate_mean_us)), Ev::initiate, r, 0, {}});
          if (down_[r] || state(r).phase != Phase::idle) break;
          const Assignment p = detail::random_proposal(cfg, rng);
          const TimeUs t = local(r, now);
          Output out;
          if (nodes_[r].initiate(p, t, out) != Reject::none) break;
          record({StepKind::initiate, r, now, t, {}, p});
          absorb(r, out, now);
          break;
        }
        case Ev::crash: {
          const TimeUs t = local(r, now);
          ++incarnations_[r];
          nodes_[r] = NodeT::restarted(cfg, r, durable_[r], detail::node_seed(opt_.seed, r, incarnations_[r]), t);
          durable_[r] = nodes_[r].durable();
          down_[r] = true;
          ++timer_gen_[r];
          scheduled_deadline_[r] = kNever;
          record({StepKind::crash, r, now, t, {}, {}});
          break;
        }
        case Ev::restart:
          down_[r] = false;
          schedule_timer(r, now);
          break;
      }
      if (!res_.ok()) break;
      check_safety();
    }
    account_roleless(now, std::max(now, end));
    res_.end_us = std::max(now, end);
    if (res_.ok() && opt_.liveness) check_liveness();
    res_.messages = messages_;
    return std::move(res_);
  }

  /// Re-executes steps in the explorer's async semantics (a step not enabled is skipped), checking
  /// S1, S2 and S3 after each. Stops at the first violation.
  static ReplayResult replay(const TeamConfig& cfg, std::uint64_t seed, const std::vector<Step>& steps) {
    ReplayResult rr;
    std::vector<NodeT> nodes;
    std::array<Durable, kMaxRobots> durable{};
    std::array<unsigned, kMaxRobots> incarnation{};
    std::array<TimeUs, kMaxRobots> last{};
    for (RobotId r = 0; r < cfg.robots; ++r) {
      nodes.emplace_back(cfg, r, detail::node_seed(seed, r, 0));
      durable[r] = nodes[r].durable();
      last[r] = INT64_MIN;
    }
    std::vector<Message> net;
    auto find = [&](const Message& m) {
      for (std::size_t i = 0; i < net.size(); ++i)
        if (net[i] == m) return static_cast<long>(i);
      return -1L;
    };
    auto absorb = [&](RobotId r, const Output& out) {
      if (out.persist) durable[r] = nodes[r].durable();
      for (const Message& m : out.messages) net.push_back(m);
    };
    for (const Step& s0 : steps) {
      Step s = s0;
      if (s.robot >= cfg.robots) continue;
      const RobotId r = s.robot;
      s.now = std::max(s.now, last[r]);
      Output out;
      bool stale = false;
      switch (s.kind) {
        case StepKind::deliver: {
          const long i = find(s.msg);
          if (i < 0 || s.msg.to != r) continue;
          net.erase(net.begin() + i);
          const NodeState before = nodes[r].state();
          nodes[r].receive(s.msg, s.now, out);
          stale = detail::stale_acted(cfg, before, s.msg, nodes[r].state(), out);
          break;
        }
        case StepKind::drop: {
          const long i = find(s.msg);
          if (i < 0) continue;
          net.erase(net.begin() + i);
          break;
        }
        case StepKind::duplicate:
          if (find(s.msg) < 0) continue;
          net.push_back(s.msg);
          break;
        case StepKind::timer:
          if (nodes[r].state().deadline == kNever) continue;
          s.now = std::max(s.now, nodes[r].state().deadline);
          nodes[r].tick(s.now, out);
          break;
        case StepKind::initiate:
          if (nodes[r].initiate(s.proposal, s.now, out) != Reject::none) continue;
          break;
        case StepKind::crash:
          ++incarnation[r];
          nodes[r] = NodeT::restarted(cfg, r, durable[r], detail::node_seed(seed, r, incarnation[r]), s.now);
          durable[r] = nodes[r].durable();
          break;
      }
      last[r] = s.now;
      absorb(r, out);
      rr.executed.push_back(s);
      Assignment h;
      bool quiet = net.empty();
      bool repair_pending = false;
      for (RobotId k = 0; k < cfg.robots; ++k) {
        const NodeState& st = nodes[k].state();
        h[k] = st.role;
        if (st.phase != Phase::idle && st.phase != Phase::backoff) quiet = false;
        if (roleless_will_retry(st)) repair_pending = true;
      }
      Violation v = Violation::none;
      if (stale) v = Violation::S3;
      else if (!detail::exclusive(cfg, h)) v = Violation::S1;
      else if (quiet && !valid_quiet(cfg, h, repair_pending)) v = Violation::S2;
      if (v != Violation::none) {
        rr.violation = v;
        rr.violation_step = rr.executed.size() - 1;
        rr.detail = describe_holdings(cfg, h);
        return rr;
      }
    }
    return rr;
  }

  /// The explorer's "repair pending" (idle, role-less, timer armed), and also a role-less robot in
  /// back-off: its retry carries a complete plan, so the team is not yet settled (a restarted robot
  /// may initiate an ordinary swap before its repair timer fires).
  static bool roleless_will_retry(const NodeState& s) {
    return s.role == kNoRole && s.deadline != kNever && (s.phase == Phase::idle || s.phase == Phase::backoff);
  }

  static bool valid_quiet(const TeamConfig& cfg, const Assignment& h, bool repair_pending) {
    const bool complete = cfg.variant == Variant::hardened && cfg.roles == cfg.robots && !repair_pending;
    return check_assignment(cfg, h, complete) == AssignmentError::ok;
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
  struct Ev {
    enum Kind : std::uint8_t { deliver, timer, initiate, crash, restart };
    TimeUs at;
    Kind kind;
    RobotId robot;
    std::uint32_t gen;
    Message msg;
    std::uint64_t order = 0;
  };
  struct Later {
    bool operator()(const Ev& a, const Ev& b) const { return a.at != b.at ? a.at > b.at : a.order > b.order; }
  };

  void push(Ev e) {
    e.order = order_++;
    heap_.push(e);
  }
  const NodeState& state(RobotId r) const { return nodes_[r].state(); }
  TimeUs local(RobotId r, TimeUs t) {
    TimeUs l = net_.local_time(r, t);
    if (l < last_local_[r]) l = last_local_[r];
    last_local_[r] = l;
    return l;
  }
  void record(const Step& s) {
    if (opt_.record) res_.trace.push_back(s);
  }
  void fail(Violation v, std::string why) {
    if (!res_.ok()) return;
    res_.violation = v;
    res_.detail = std::move(why);
  }

  void schedule_timer(RobotId r, TimeUs now) {
    const TimeUs d = state(r).deadline;
    if (d == scheduled_deadline_[r] && !down_[r]) return;
    ++timer_gen_[r];
    scheduled_deadline_[r] = d;
    if (d == kNever || down_[r]) return;
    push({std::max(now, net_.true_time(r, d)), Ev::timer, r, timer_gen_[r], {}});
  }

  void absorb(RobotId r, const Output& out, TimeUs now) {
    if (out.persist) durable_[r] = nodes_[r].durable();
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
        record({StepKind::drop, m.to, now, 0, m, {}});
        continue;
      }
      for (std::uint8_t k = 0; k < v.copies; ++k) {
        if (k > 0) record({StepKind::duplicate, m.to, now, 0, m, {}});
        push({v.arrival[k], Ev::deliver, m.to, 0, m});
        ++in_flight_;
      }
    }
    schedule_timer(r, now);
  }

  void account_roleless(TimeUs from, TimeUs to) {
    if (to <= from || opt_.team.roles != opt_.team.robots) return;
    int roleless = 0;
    for (RobotId r = 0; r < n_; ++r) roleless += state(r).role == kNoRole ? 1 : 0;
    res_.swaps.roleless_robot_seconds += static_cast<double>(roleless) * static_cast<double>(to - from) * 1e-6;
  }

  void check_safety() {
    Assignment h;
    bool quiet = in_flight_ == 0;
    bool repair_pending = false;
    for (RobotId r = 0; r < n_; ++r) {
      const NodeState& s = state(r);
      h[r] = s.role;
      if (s.phase != Phase::idle && s.phase != Phase::backoff) quiet = false;
      if (roleless_will_retry(s)) repair_pending = true;
    }
    if (!detail::exclusive(opt_.team, h)) return fail(Violation::S1, describe_holdings(opt_.team, h));
    if (quiet && !valid_quiet(opt_.team, h, repair_pending)) return fail(Violation::S2, describe_holdings(opt_.team, h));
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
  std::vector<NodeT> nodes_;
  std::array<Durable, kMaxRobots> durable_{};
  std::array<unsigned, kMaxRobots> incarnations_{};
  std::array<bool, kMaxRobots> down_{};
  std::array<std::uint32_t, kMaxRobots> timer_gen_{};
  std::array<TimeUs, kMaxRobots> scheduled_deadline_ = filled_never();
  std::array<TimeUs, kMaxRobots> last_local_ = filled_min();
  std::priority_queue<Ev, std::vector<Ev>, Later> heap_;
  std::uint64_t order_ = 0;
  std::uint64_t in_flight_ = 0;
  std::uint64_t messages_ = 0;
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
                         std::size_t max_replays = 20000) {
  auto fails = [&](const std::vector<Step>& s, std::vector<Step>* executed) {
    const ReplayResult r = Engine<NodeT>::replay(cfg, seed, s);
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
