// The hardened variant, transition by transition and fault by fault.
#include <gtest/gtest.h>

#include "team_harness.hpp"

namespace roleswap::testing {
namespace {

TEST(Hardened, UncontendedSwapCommitsInThreeRoundTrips) {
  TestTeam team(four_robots());
  ASSERT_EQ(team.initiate(1, paper_swap()), Reject::none);
  EXPECT_EQ(team.deliver_rounds(), 6);  // LOCK, ACKLOCK, SWAP, ACKSWAP, COMMIT, ACKCOMMIT
  EXPECT_EQ(team.holdings(), paper_swap());
  EXPECT_FALSE(team.any_locked());
  EXPECT_EQ(team.count(1, EventKind::swap_committed), 1);
  EXPECT_EQ(team.count(1, EventKind::swap_settled), 1);
  EXPECT_TRUE(team.events(1).back().retry);  // settled complete
  EXPECT_FALSE(team.ever_shared());
}

TEST(Hardened, RoundTripsDoNotGrowWithTeamSize) {
  for (std::uint8_t n : {std::uint8_t{2}, std::uint8_t{5}, std::uint8_t{11}, std::uint8_t{16}}) {
    TeamConfig cfg;
    cfg.robots = n;
    cfg.roles = n;
    cfg.initial = TeamConfig::identity_assignment(n);
    TestTeam team(cfg);
    Assignment rotated;
    for (std::uint8_t r = 0; r < n; ++r) rotated[r] = static_cast<RoleId>((r + 1) % n);
    ASSERT_EQ(team.initiate(0, rotated), Reject::none);
    EXPECT_EQ(team.deliver_rounds(), 6) << int{n} << " robots";
    EXPECT_EQ(team.holdings(), rotated);
    EXPECT_FALSE(team.ever_shared());
    EXPECT_EQ(team.overflowed(), 0u);
  }
}

TEST(Hardened, OldHolderLetsGoBeforeNewHolderTakes) {
  // Deliver the SWAP to the new forward (robot 1) first and the COMMITs in the worst order: S1 holds
  // because nobody takes a role before every robot has released.
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(2);  // LOCK + ACKLOCK
  ASSERT_EQ(team.node(1).phase(), Phase::swapping);
  EXPECT_EQ(team.node(1).role(), kNoRole);  // the initiator let go of halfback already
  while (!team.in_flight().empty()) {
    team.deliver(team.in_flight().size() - 1);  // newest first
    ASSERT_TRUE(team.exclusive());
  }
  EXPECT_EQ(team.holdings(), paper_swap());
}

TEST(Hardened, RejectsInvalidProposals) {
  TestTeam team(four_robots());
  Assignment twice = paper_swap();
  twice[2] = 3;
  EXPECT_EQ(team.initiate(1, twice), Reject::invalid_proposal);
  Assignment goalie_moved = paper_swap();
  goalie_moved[0] = 1;
  goalie_moved[2] = 0;
  EXPECT_EQ(team.initiate(1, goalie_moved), Reject::invalid_proposal);
  Assignment incomplete = paper_swap();
  incomplete[3] = kNoRole;
  EXPECT_EQ(team.initiate(1, incomplete), Reject::invalid_proposal);
  Assignment out_of_range = paper_swap();
  out_of_range[3] = 7;
  EXPECT_EQ(team.initiate(1, out_of_range), Reject::invalid_proposal);
  EXPECT_TRUE(team.in_flight().empty());
}

TEST(Hardened, LockedRobotRefusesAnotherLockWithNack) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver(static_cast<std::size_t>(team.find(MsgType::lock, 1, 2)));
  ASSERT_EQ(team.node(2).phase(), Phase::locked);
  EXPECT_EQ(team.initiate(2, paper_swap()), Reject::busy);
  team.initiate(3, paper_swap());  // a concurrent initiator
  team.deliver(static_cast<std::size_t>(team.find(MsgType::lock, 3, 2)));
  EXPECT_EQ(team.rejected(2, Reject::busy), 1);
  EXPECT_GE(team.find(MsgType::nack, 2, 3), 0);
}

TEST(Hardened, ConcurrentInitiatorsNeverShareARoleAndOneEventuallyCommits) {
  TestTeam team(four_robots());
  Assignment other;  // floater and forward swap
  other[0] = 0;
  other[1] = 1;
  other[2] = 3;
  other[3] = 2;
  ASSERT_EQ(team.initiate(1, paper_swap()), Reject::none);
  ASSERT_EQ(team.initiate(3, other), Reject::none);
  team.run_until_quiet();
  EXPECT_FALSE(team.ever_shared());
  EXPECT_FALSE(team.any_locked());
  EXPECT_GE(team.count(1, EventKind::swap_committed) + team.count(3, EventKind::swap_committed), 1);
  const Assignment h = team.holdings();
  EXPECT_EQ(check_assignment(team.config(), h), AssignmentError::ok);
}

TEST(Hardened, ParticipantUnlocksOnTimerWhenInitiatorFallsSilentBeforeSwap) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  for (RobotId r : {RobotId{0}, RobotId{2}, RobotId{3}}) team.deliver(static_cast<std::size_t>(team.find(MsgType::lock, 1, r)));
  team.drop_all([](const Message&) { return true; });  // the initiator never hears back
  for (RobotId r : {RobotId{0}, RobotId{2}, RobotId{3}}) {
    ASSERT_EQ(team.node(r).phase(), Phase::locked);
    team.fire_timer(r);
    EXPECT_EQ(team.node(r).phase(), Phase::idle);
    EXPECT_EQ(team.node(r).role(), r);  // still the role it had
  }
  EXPECT_EQ(team.count(2, EventKind::unlocked), 1);
}

TEST(Hardened, ReleasedRobotNeverRevertsOnTimerAndLearnsTheOutcome) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(4);  // up to ACKSWAP; COMMITs now in flight
  ASSERT_EQ(team.node(1).phase(), Phase::committing);
  ASSERT_EQ(team.drop_all([](const Message& m) { return m.type == MsgType::commit && m.to == 2; }), 1);
  team.deliver_rounds();  // the others commit
  ASSERT_EQ(team.node(2).phase(), Phase::released);
  EXPECT_EQ(team.node(2).role(), kNoRole);
  // The initiator resends the COMMIT; lose those too, until it gives up.
  for (int i = 0; i < 10 && team.node(1).phase() == Phase::committing; ++i) {
    team.fire_timer(1);
    team.drop_all([](const Message& m) { return m.to == 2; });
  }
  ASSERT_EQ(team.node(1).phase(), Phase::idle);
  // Robot 2's timer: it must not fall back to floater (robot 3 holds it now) but ask again.
  team.fire_timer(2);
  EXPECT_EQ(team.node(2).role(), kNoRole);
  EXPECT_EQ(team.node(2).phase(), Phase::released);
  ASSERT_GE(team.find(MsgType::ack_swap, 2, 1), 0);
  team.deliver_rounds();  // the initiator answers with the recorded decision
  EXPECT_EQ(team.node(2).role(), 1);
  EXPECT_EQ(team.holdings(), paper_swap());
  EXPECT_FALSE(team.ever_shared());
}

TEST(Hardened, MissingAckSwapRollsEveryoneBack) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(3);  // LOCK, ACKLOCK, SWAP: all released; ACKSWAPs in flight
  team.drop_all([](const Message& m) { return m.type == MsgType::ack_swap && m.from == 3; });
  team.deliver_rounds();
  // Resends of SWAP are answered, but robot 3's answers keep getting lost.
  while (team.node(1).phase() == Phase::swapping) {
    team.fire_timer(1);
    team.deliver_rounds(1);
    team.drop_all([](const Message& m) { return m.type == MsgType::ack_swap && m.from == 3; });
  }
  EXPECT_EQ(team.node(1).phase(), Phase::rolling_back);
  EXPECT_EQ(team.count(1, EventKind::swap_rolled_back), 1);
  team.run_until_quiet();
  EXPECT_EQ(team.holdings(), TeamConfig::identity_assignment(4));
  EXPECT_FALSE(team.ever_shared());
  EXPECT_FALSE(team.any_locked());
}

TEST(Hardened, DuplicatedMessagesChangeNothing) {
  TestTeam once(four_robots());
  TestTeam twice(four_robots());
  once.initiate(1, paper_swap());
  twice.initiate(1, paper_swap());
  once.run_until_quiet();
  // Every message of the swap arrives twice (the copy later).
  for (int i = 0; i < 400 && !twice.in_flight().empty(); ++i) {
    if (i % 2 == 0) twice.duplicate(0);
    twice.deliver(0);
  }
  twice.run_until_quiet();
  EXPECT_EQ(twice.holdings(), once.holdings());
  EXPECT_FALSE(twice.ever_shared());
  EXPECT_GT(twice.count(1, EventKind::message_rejected), 0);  // late copies are refused, and counted
}

TEST(Hardened, ReplayedLockOfAFinishedAttemptIsRefused) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  const Message old_lock = team.copy_of(MsgType::lock, 1, 3);
  team.run_until_quiet();
  ASSERT_EQ(team.holdings(), paper_swap());
  const NodeState before = team.node(3).state();
  team.inject(old_lock);  // a copy delayed past the end of its attempt
  EXPECT_EQ(team.node(3).state(), before);
  EXPECT_EQ(team.rejected(3, Reject::stale_attempt), 1);
  ASSERT_EQ(team.in_flight().size(), 1u);
  EXPECT_EQ(team.in_flight()[0].msg.type, MsgType::nack);
}

TEST(Hardened, StaleSwapAndCommitAreRefused) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(2);
  const Message old_swap = team.copy_of(MsgType::swap, 1, 3);
  team.deliver_rounds(2);
  const Message old_commit = team.copy_of(MsgType::commit, 1, 3);
  team.run_until_quiet();
  const NodeState before = team.node(3).state();
  team.inject(old_swap);
  EXPECT_EQ(team.node(3).state(), before);
  EXPECT_EQ(team.rejected(3, Reject::not_locked), 1);
  team.inject(old_commit);  // already applied: acknowledged again, nothing changes
  EXPECT_EQ(team.node(3).state(), before);
  EXPECT_EQ(team.holdings(), paper_swap());
}

TEST(Hardened, RestartedParticipantGetsAFreeRoleBackByRepair) {
  TestTeam team(four_robots());
  team.crash_and_restart(3);
  EXPECT_EQ(team.node(3).role(), kNoRole);
  EXPECT_NE(team.node(3).deadline(), kNever);  // repair timer armed
  team.run_until_quiet();
  EXPECT_EQ(team.node(3).role(), 3);
  EXPECT_EQ(team.holdings(), TeamConfig::identity_assignment(4));
  EXPECT_FALSE(team.ever_shared());
}

TEST(Hardened, RestartedInitiatorAnswersAbortForAnUndecidedAttempt) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(3);  // everyone released; ACKSWAPs in flight
  team.drop_all([](const Message&) { return true; });
  team.crash_and_restart(1);
  // Released robots ask again; the restarted initiator knows it never committed: abort.
  for (RobotId r : {RobotId{0}, RobotId{2}, RobotId{3}}) team.fire_timer(r);
  team.deliver_rounds();
  for (RobotId r : {RobotId{0}, RobotId{2}, RobotId{3}}) EXPECT_EQ(team.node(r).role(), r);
  team.run_until_quiet();  // and robot 1 gets the halfback role back by repair
  EXPECT_EQ(team.holdings(), TeamConfig::identity_assignment(4));
  EXPECT_FALSE(team.ever_shared());
}

TEST(Hardened, RestartedInitiatorAnswersCommitForADecidedAttempt) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(4);  // decided commit; COMMITs in flight
  team.drop_all([](const Message&) { return true; });
  team.crash_and_restart(1);
  for (RobotId r : {RobotId{0}, RobotId{2}, RobotId{3}}) team.fire_timer(r);
  team.deliver_rounds();
  EXPECT_EQ(team.node(2).role(), 1);
  EXPECT_EQ(team.node(3).role(), 2);
  team.run_until_quiet();
  EXPECT_EQ(team.holdings(), paper_swap());
  EXPECT_FALSE(team.ever_shared());
}

TEST(Hardened, RestartedRobotRefusesItsOldAttemptsMessages) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(4);
  team.duplicate(static_cast<std::size_t>(team.find(MsgType::commit, 1, 3)));
  team.crash_and_restart(3);  // 3 had released its forward role; its COMMIT is in flight
  team.deliver_rounds();
  EXPECT_EQ(team.node(3).role(), kNoRole);  // neither COMMIT is acted upon by the new incarnation
  EXPECT_GE(team.rejected(3, Reject::not_locked), 1);
  team.run_until_quiet();
  EXPECT_EQ(team.node(3).role(), 2);  // repaired into the free floater role
  EXPECT_FALSE(team.ever_shared());
}

TEST(Hardened, LockPhaseAbortBacksOffAndRetries) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.drop_all([](const Message& m) { return m.to == 3; });  // robot 3 never hears the LOCK
  team.deliver_rounds();
  team.fire_timer(1);
  EXPECT_EQ(team.node(1).phase(), Phase::backoff);
  ASSERT_EQ(team.count(1, EventKind::swap_aborted), 1);
  EXPECT_TRUE(team.events(1).back().retry);
  const TimeUs wait = team.node(1).deadline() - team.now();
  EXPECT_GE(wait, team.config().timing.backoff_min_us);
  EXPECT_LE(wait, team.config().timing.backoff_max_us);
  team.run_until_quiet();
  EXPECT_EQ(team.holdings(), paper_swap());
  EXPECT_FALSE(team.ever_shared());
}

TEST(Hardened, ForeignAndMalformedMessagesAreRejectedWithoutEffect) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  const Message lock = team.in_flight().at(static_cast<std::size_t>(team.find(MsgType::lock, 1, 2))).msg;
  struct Case {
    const char* name;
    Message m;
    Reject why;
  };
  std::vector<Case> cases;
  Message m = lock;
  m.team = 77;
  cases.push_back({"foreign team", m, Reject::wrong_team});
  m = lock;
  m.from = 9;
  cases.push_back({"unknown sender", m, Reject::unknown_robot});
  m = lock;
  m.to = 3;
  cases.push_back({"addressed to another", m, Reject::not_for_me});
  m = lock;
  m.from = 2;
  cases.push_back({"from self", m, Reject::from_self});
  m = lock;
  m.attempt.initiator = 3;
  cases.push_back({"lock naming another initiator", m, Reject::inconsistent});
  m = lock;
  m.type = static_cast<MsgType>(42);
  cases.push_back({"unknown type", m, Reject::bad_type});
  m = lock;
  m.type = MsgType::ack_lock;
  m.role = 9;
  m.attempt.initiator = 2;
  cases.push_back({"role out of range", m, Reject::role_out_of_range});
  for (const Case& c : cases) {
    const NodeState before = team.node(2).state();
    Output out;
    team.node(2).receive(c.m, team.now(), out);
    EXPECT_EQ(team.node(2).state(), before) << c.name;
    ASSERT_EQ(out.events.size(), 1u) << c.name;
    EXPECT_EQ(out.events[0].kind, EventKind::message_rejected) << c.name;
    EXPECT_EQ(out.events[0].detail, static_cast<std::uint8_t>(c.why)) << c.name;
    EXPECT_TRUE(out.messages.empty()) << c.name;
  }
}

TEST(Hardened, SwapWithAnInvalidPlanIsRejected) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(2);
  Message swap = team.in_flight().at(static_cast<std::size_t>(team.find(MsgType::swap, 1, 2))).msg;
  swap.plan[3] = 1;  // halfback twice
  Output out;
  const NodeState before = team.node(2).state();
  team.node(2).receive(swap, team.now(), out);
  EXPECT_EQ(team.node(2).state(), before);
  ASSERT_EQ(out.events.size(), 1u);
  EXPECT_EQ(out.events[0].detail, static_cast<std::uint8_t>(Reject::invalid_plan));
}

TEST(Hardened, PersistIsRequestedWheneverDurableStateChanges) {
  TeamConfig cfg = four_robots();
  Node n(cfg, 1, 7);
  Output out;
  ASSERT_EQ(n.initiate(paper_swap(), 0, out), Reject::none);
  EXPECT_TRUE(out.persist);
  const Durable d = n.durable();
  EXPECT_EQ(d.promised, n.attempt());
  // Receiving a message that changes nothing durable asks for nothing.
  Output out2;
  Message junk = out.messages[0];
  junk.team = 5;
  n.receive(junk, 0, out2);
  EXPECT_FALSE(out2.persist);
}


TEST(Hardened, DuplicateLockIsAcknowledgedAgain) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  const Message lock = team.copy_of(MsgType::lock, 1, 2);
  team.deliver(static_cast<std::size_t>(team.find(MsgType::lock, 1, 2)));
  team.drop_all([](const Message& m) { return m.type == MsgType::ack_lock; });  // the first ACKLOCK is lost
  team.inject(lock);
  EXPECT_GE(team.find(MsgType::ack_lock, 2, 1), 0);
  EXPECT_EQ(team.node(2).phase(), Phase::locked);
}

TEST(Hardened, AckSwapWhileCommittingGetsTheOutcomeAgain) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.deliver_rounds(3);
  const Message ack = team.copy_of(MsgType::ack_swap, 2, 1);
  team.deliver_rounds(1);  // every ACKSWAP in: committing
  ASSERT_EQ(team.node(1).phase(), Phase::committing);
  team.drop_all([](const Message&) { return true; });
  team.inject(ack);  // robot 2 asks again (its COMMIT was lost)
  ASSERT_EQ(team.in_flight().size(), 1u);
  EXPECT_EQ(team.in_flight()[0].msg.type, MsgType::commit);
  EXPECT_EQ(team.in_flight()[0].msg.to, 2);
}

TEST(Hardened, BackoffIsPreemptedByAnotherRobotsLock) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  team.drop_all([](const Message&) { return true; });
  team.fire_timer(1);
  ASSERT_EQ(team.node(1).phase(), Phase::backoff);
  EXPECT_EQ(team.initiate(1, paper_swap()), Reject::backing_off);
  team.initiate(3, paper_swap());
  team.deliver(static_cast<std::size_t>(team.find(MsgType::lock, 3, 1)));
  EXPECT_EQ(team.node(1).phase(), Phase::locked);
  const Event& last_abort = *std::find_if(team.events(1).rbegin(), team.events(1).rend(),
                                          [](const Event& e) { return e.kind == EventKind::swap_aborted; });
  EXPECT_EQ(last_abort.detail, static_cast<std::uint8_t>(AbortCause::preempted));
  EXPECT_FALSE(last_abort.retry);
  team.run_until_quiet();
  EXPECT_EQ(team.holdings(), paper_swap());
}

TEST(Hardened, StaleNackMakesTheInitiatorNumberAboveItsTeammates) {
  TestTeam team(four_robots());
  // Robot 3 runs many attempts first, so its teammates' promises are far ahead of robot 1's counter.
  for (int i = 0; i < 5; ++i) {
    team.initiate(3, i % 2 ? TeamConfig::identity_assignment(4) : paper_swap());
    team.run_until_quiet();
  }
  const std::uint32_t ahead = team.node(2).attempt().seq;
  ASSERT_GE(ahead, 5u);
  // Robot 1 heard all of that, so it numbers above it; a robot that did not (restarted with old
  // durable state) is told by the NACKs and renumbers.
  team.initiate(1, paper_swap());
  EXPECT_GT(team.node(1).attempt().seq, ahead);
  team.run_until_quiet();
  EXPECT_EQ(team.holdings(), paper_swap());
}


TEST(Hardened, PromiseNeverGoesBackwardsAfterAFarJump) {
  // Found by the libFuzzer node harness: a LOCK numbered far above everything heard was accepted,
  // the Lamport counter refused the jump, and the robot's next own attempt was numbered below its
  // promise. Now such a LOCK is refused, and own attempts are numbered above the promise.
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  Message far = team.copy_of(MsgType::lock, 1, 2);
  far.attempt.seq = 1u << 25;
  const NodeState before = team.node(2).state();
  team.inject(far);
  EXPECT_EQ(team.node(2).state(), before);
  EXPECT_EQ(team.rejected(2, Reject::inconsistent), 1);
  // A large but believable jump is accepted, and the next own attempt is numbered above it.
  Message big = far;
  big.attempt.seq = (1u << 24) - 5;
  team.drop_all([](const Message&) { return true; });
  team.inject(big);
  ASSERT_EQ(team.node(2).phase(), Phase::locked);
  team.fire_timer(2);
  ASSERT_EQ(team.node(2).phase(), Phase::idle);
  ASSERT_EQ(team.initiate(2, paper_swap()), Reject::none);
  EXPECT_GT(team.node(2).attempt().seq, big.attempt.seq);
}

TEST(Hardened, RefusesToInitiateWhenNumbersAreExhausted) {
  TeamConfig cfg = four_robots();
  NodeState s = Node(cfg, 1, 1).state();
  s.attempt = Attempt{UINT32_MAX, 0, 3};
  s.seq = UINT32_MAX;
  Node n(cfg, s);
  Output out;
  EXPECT_EQ(n.initiate(paper_swap(), 0, out), Reject::exhausted);
  EXPECT_TRUE(out.messages.empty());
}

}  // namespace
}  // namespace roleswap::testing
