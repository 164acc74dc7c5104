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

// A whole hardened team under a random schedule of deliveries, losses, duplicates, timer firings,
// initiations and crashes. S1 must hold after every step; once faults stop, every lock is released
// (L1) and every robot holds a role again (L2).
RC_GTEST_PROP(TeamProperties, HardenedKeepsRolesExclusiveUnderEveryFault, ()) {
  TeamConfig cfg = four_robots(Variant::hardened);
  cfg.robots = static_cast<std::uint8_t>(*rc::gen::inRange(2, 7));
  cfg.roles = cfg.robots;
  cfg.initial = TeamConfig::identity_assignment(cfg.roles);
  TestTeam team(cfg, *rc::gen::arbitrary<std::uint64_t>());
  std::vector<Assignment> proposals;
  for (int k = 0; k < 4; ++k) {
    // A random permutation of the roles 1..n-1 (role 0, the goalie, stays pinned to robot 0).
    Assignment p = TeamConfig::identity_assignment(cfg.roles);
    for (std::size_t i = cfg.roles - 1; i > 1; --i)
      std::swap(p[i], p[static_cast<std::size_t>(*rc::gen::inRange<std::size_t>(1, i + 1))]);
    proposals.push_back(p);
  }
  const int steps = *rc::gen::inRange(1, 300);
  for (int i = 0; i < steps; ++i) {
    const int what = *rc::gen::inRange(0, 100);
    const auto r = static_cast<RobotId>(*rc::gen::inRange<int>(0, cfg.robots));
    const std::size_t inflight = team.in_flight().size();
    if (what < 50 && inflight > 0) {
      team.deliver(static_cast<std::size_t>(*rc::gen::inRange<std::size_t>(0, inflight)));
    } else if (what < 60 && inflight > 0) {
      team.drop(static_cast<std::size_t>(*rc::gen::inRange<std::size_t>(0, inflight)));
    } else if (what < 66 && inflight > 0) {
      team.duplicate(static_cast<std::size_t>(*rc::gen::inRange<std::size_t>(0, inflight)));
    } else if (what < 85) {
      team.fire_timer(r);
    } else if (what < 97) {
      team.initiate(r, *rc::gen::elementOf(proposals));
    } else {
      team.crash_and_restart(r, *rc::gen::arbitrary<std::uint64_t>());
    }
    RC_ASSERT(team.exclusive());
  }
  RC_CLASSIFY(team.count_all(EventKind::swap_committed) > 0, "a swap committed under faults");
  team.run_until_quiet();
  RC_ASSERT(team.exclusive());
  RC_ASSERT(!team.any_locked());
  RC_ASSERT(check_assignment(cfg, team.holdings()) == AssignmentError::ok);
  RC_ASSERT(team.overflowed() == 0u);
}

}  // namespace
}  // namespace roleswap::testing
