// Property tests (rapidcheck): random inputs into one node, and random schedules with every fault
// into a whole team. The explorer (model/) checks the same properties exhaustively within bounds.
#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include "team_harness.hpp"

namespace roleswap::testing {
namespace {

const std::vector<Variant> kVariants = {Variant::hardened, Variant::paper_resend, Variant::paper_rollback};

rc::Gen<Message> arbitrary_message(const TeamConfig& cfg) {
  // Mostly well-formed for this team (so that deep transitions are reached), sometimes anything.
  return rc::gen::exec([&cfg] {
    auto pick = [](int lo, int hi) { return *rc::gen::inRange(lo, hi); };
    auto role = [&] {
      const int v = pick(0, cfg.roles + 2);
      return v >= cfg.roles ? (v == cfg.roles ? kNoRole : RoleId{9}) : static_cast<RoleId>(v);
    };
    Message m;
    m.type = static_cast<MsgType>(pick(0, 12));
    m.team = pick(0, 10) == 0 ? *rc::gen::arbitrary<std::uint16_t>() : cfg.team_id;
    m.from = static_cast<RobotId>(pick(0, cfg.robots + 1));
    m.to = static_cast<RobotId>(pick(0, cfg.robots));
    m.attempt.seq = static_cast<std::uint32_t>(pick(0, 6));
    m.attempt.incarnation = static_cast<std::uint16_t>(pick(0, 2));
    const int who = pick(0, 3);
    m.attempt.initiator = who == 0 ? m.from : who == 1 ? m.to : static_cast<RobotId>(pick(0, cfg.robots));
    m.role = role();
    m.detail = static_cast<std::uint8_t>(pick(0, 3));
    m.hint_seq = static_cast<std::uint32_t>(pick(0, 8));
    for (std::size_t r = 0; r < cfg.robots; ++r) {
      const RoleId x = role();
      m.plan[r] = x == 9 ? kNoRole : x;
    }
    return m;
  });
}

// What a single node must never do, whatever it is fed.
void check_node_invariants(const Node& n, const Output& out) {
  const TeamConfig& cfg = n.config();
  RC_ASSERT(n.role() == kNoRole || n.role() < cfg.roles);
  RC_ASSERT(static_cast<std::uint8_t>(n.phase()) <= static_cast<std::uint8_t>(Phase::rolling_back));
  RC_ASSERT(out.messages.size() < Output::kMaxMessages);
  RC_ASSERT(out.events.size() < Output::kMaxEvents);
  if (cfg.pinned_robot[0] != kNoRobot && n.role() == 0) RC_ASSERT(n.self() == cfg.pinned_robot[0]);
  for (const Message& m : out.messages) {
    // Everything a node sends is a valid message of its team.
    RC_ASSERT(m.from == n.self());
    const Decoded d = decode(encode(m, cfg.robots), cfg);
    RC_ASSERT(d.ok());
    RC_ASSERT(d.message == m);
  }
  if (cfg.variant == Variant::hardened && n.phase() == Phase::released) {
    // A released robot holds nothing, or the role it keeps under the plan.
    RC_ASSERT(n.role() == kNoRole || n.role() == n.state().plan[n.self()]);
  }
}

RC_GTEST_PROP(NodeProperties, ArbitraryInputsNeverBreakANode, ()) {
  const Variant v = *rc::gen::elementOf(kVariants);
  TeamConfig cfg = four_robots(v);
  const auto self = static_cast<RobotId>(*rc::gen::inRange<int>(0, 4));
  Node n(cfg, self, *rc::gen::arbitrary<std::uint64_t>());
  TimeUs now = 0;
  const int steps = *rc::gen::inRange(1, 80);
  for (int i = 0; i < steps; ++i) {
    Output out;
    const int what = *rc::gen::inRange(0, 10);
    if (what < 7) {
      n.receive(*arbitrary_message(cfg), now, out);
    } else if (what < 9) {
      now += *rc::gen::inRange<TimeUs>(0, 600'000);
      n.tick(now, out);
    } else {
      Assignment p = TeamConfig::identity_assignment(4);
      if (*rc::gen::arbitrary<bool>()) p = paper_swap();
      n.initiate(p, now, out);
    }
    check_node_invariants(n, out);
  }
}

RC_GTEST_PROP(NodeProperties, SameInputsSameState, ()) {
  TeamConfig cfg = four_robots(*rc::gen::elementOf(kVariants));
  const auto seed = *rc::gen::arbitrary<std::uint64_t>();
  const auto msgs = *rc::gen::container<std::vector<Message>>(arbitrary_message(cfg));
  Node a(cfg, 2, seed), b(cfg, 2, seed);
  TimeUs now = 0;
  for (const Message& m : msgs) {
    Output oa, ob;
    a.receive(m, now, oa);
    b.receive(m, now, ob);
    now += 50'000;
    a.tick(now, oa);
    b.tick(now, ob);
    RC_ASSERT(a == b);
    RC_ASSERT(a.hash() == b.hash());
    RC_ASSERT(oa.messages.size() == ob.messages.size());
  }
}

// A whole hardened team under a random schedule of deliveries in any order, losses, duplicates,
// timer firings at any moment, concurrent initiations and crashes. S1 must hold after every step;
// once faults stop, every lock is released (L1) and every robot holds a role again (L2).
// The schedule is drawn from one seed (rapidcheck's generators scale with its size parameter, which
// would keep schedules short and nearly FIFO); the failing seed is what rapidcheck reports.
RC_GTEST_PROP(TeamProperties, HardenedKeepsRolesExclusiveUnderEveryFault, ()) {
  const auto seed = *rc::gen::arbitrary<std::uint64_t>();
  SplitMix64 g(seed);
  TeamConfig cfg = four_robots(Variant::hardened);
  cfg.robots = static_cast<std::uint8_t>(2 + g.below(5));
  cfg.roles = cfg.robots;
  cfg.initial = TeamConfig::identity_assignment(cfg.roles);
  TestTeam team(cfg, seed);
  // Swarm testing: every run draws its own fault weights (percent of steps).
  const auto loss = g.below(12), dup = g.below(8), timers = 2 + g.below(10), initiations = 1 + g.below(6);
  const auto crashes = g.below(3);
  std::vector<Assignment> proposals;
  for (int k = 0; k < 4; ++k) {
    // A random permutation of the roles 1..n-1 (role 0, the goalie, stays pinned to robot 0).
    Assignment p = TeamConfig::identity_assignment(cfg.roles);
    for (std::size_t i = cfg.roles - 1; i > 1; --i) std::swap(p[i], p[1 + g.below(i)]);
    proposals.push_back(p);
  }
  const auto steps = 50 + g.below(600);
  for (std::uint64_t i = 0; i < steps; ++i) {
    const auto r = static_cast<RobotId>(g.below(cfg.robots));
    const std::size_t inflight = team.in_flight().size();
    auto roll = g.below(100 + loss + dup + timers + initiations + crashes);
    if (inflight > 0 && roll < 100) {
      team.deliver(g.below(inflight));  // any order: the network reorders freely
    } else if (inflight > 0 && (roll -= 100) < loss) {
      team.drop(g.below(inflight));
    } else if (inflight > 0 && (roll -= loss) < dup) {
      team.duplicate(g.below(inflight));
    } else if (roll < 100 + loss + dup + timers) {
      team.fire_timer(r);  // a timer may fire at any moment (asynchronous timing)
    } else if (roll < 100 + loss + dup + timers + initiations) {
      team.initiate(r, proposals[g.below(proposals.size())]);
    } else {
      team.crash_and_restart(r, g.next());
    }
    RC_ASSERT(team.exclusive());
  }
  RC_CLASSIFY(team.count_all(EventKind::swap_committed) > 0, "a swap committed under faults");
  RC_CLASSIFY(team.count_all(EventKind::swap_rolled_back) > 0, "a swap rolled back");
  team.run_until_quiet();
  RC_ASSERT(team.exclusive());
  RC_ASSERT(!team.any_locked());
  RC_ASSERT(check_assignment(cfg, team.holdings()) == AssignmentError::ok);
  RC_ASSERT(team.overflowed() == 0u);
}

}  // namespace
}  // namespace roleswap::testing
