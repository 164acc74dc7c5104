// The paper's variants, exactly as written: what they do, and the failures they allow.
#include <gtest/gtest.h>

#include "team_harness.hpp"

namespace roleswap::testing {
namespace {

class Paper : public ::testing::TestWithParam<Variant> {};

TEST_P(Paper, UncontendedSwapCommitsInTwoRoundTrips) {
  TestTeam team(four_robots(GetParam()));
  ASSERT_EQ(team.initiate(1, paper_swap()), Reject::none);
  EXPECT_EQ(team.deliver_rounds(), 4);  // LOCK, ACKLOCK, SWAP, ACKSWAP
  EXPECT_EQ(team.holdings(), paper_swap());
  EXPECT_EQ(team.count(1, EventKind::swap_committed), 1);
  EXPECT_FALSE(team.any_locked());
}

TEST_P(Paper, TakesANewRoleBeforeItsOldHolderLetsGoEvenOnAPerfectNetwork) {
  // Section VII: a robot takes its new role on receiving SWAP. The initiator (halfback -> forward)
  // takes forward at once, while robot 3 still plays forward until its SWAP arrives.
  TestTeam team(four_robots(GetParam()));
  team.initiate(1, paper_swap());
  team.deliver_rounds(2);
  EXPECT_EQ(team.node(1).role(), 3);
  EXPECT_EQ(team.node(3).role(), 3);
  EXPECT_FALSE(team.exclusive());
  team.deliver_rounds();
  EXPECT_TRUE(team.exclusive());  // and it heals once every SWAP has arrived
}

TEST_P(Paper, ADelayedLockOfAnOldAttemptLocksAnIdleRobot) {
  // The paper keeps the (sender, sequence) of the current lock only: an old LOCK that arrives late
  // finds an unlocked robot and locks it (the hardened variant refuses it as stale).
  TestTeam team(four_robots(GetParam()));
  team.initiate(1, paper_swap());
  const Message old_lock = team.copy_of(MsgType::lock, 1, 3);
  team.run_until_quiet();
  team.inject(old_lock);
  EXPECT_EQ(team.node(3).phase(), Phase::locked);
  EXPECT_EQ(team.count(3, EventKind::locked), 2);
}

INSTANTIATE_TEST_SUITE_P(Variants, Paper, ::testing::Values(Variant::paper_resend, Variant::paper_rollback),
                         [](const ::testing::TestParamInfo<Variant>& param_info) { return std::string(param_info.param == Variant::paper_resend ? "Resend" : "Rollback"); });

TEST(PaperResend, LostSwapIsResentToTheSilentRobot) {
  TestTeam team(four_robots(Variant::paper_resend));
  team.initiate(1, paper_swap());
  team.deliver_rounds(2);
  ASSERT_EQ(team.drop_all([](const Message& m) { return m.type == MsgType::swap && m.to == 2; }), 1);
  team.deliver_rounds();
  EXPECT_EQ(team.node(2).role(), 2);  // still floater: never got its SWAP
  team.fire_timer(1);                 // resend to robot 2 only
  ASSERT_EQ(team.in_flight().size(), 1u);
  team.deliver_rounds();
  EXPECT_EQ(team.holdings(), paper_swap());
  EXPECT_EQ(team.count(1, EventKind::swap_committed), 1);
}

TEST(PaperResend, GivingUpLeavesTwoRobotsWithOneRole) {
  // Robot 3 never hears the SWAP: the initiator took forward and robot 3 keeps it.
  TestTeam team(four_robots(Variant::paper_resend));
  team.initiate(1, paper_swap());
  team.deliver_rounds(2);
  for (int i = 0; i < 10 && team.node(1).phase() == Phase::swapping; ++i) {
    team.drop_all([](const Message& m) { return m.type == MsgType::swap && m.to == 3; });
    team.deliver_rounds();
    team.fire_timer(1);
  }
  team.run_until_quiet();
  EXPECT_EQ(team.count(1, EventKind::swap_aborted), 1);
  EXPECT_FALSE(team.exclusive());
}

TEST(PaperRollback, MissingAckSwapRollsBackRobotsThatTookTheSwap) {
  TestTeam team(four_robots(Variant::paper_rollback));
  team.initiate(1, paper_swap());
  team.deliver_rounds(3);  // everyone took the SWAP; ACKSWAPs in flight
  team.drop_all([](const Message& m) { return m.type == MsgType::ack_swap && m.from == 3; });
  team.deliver_rounds();
  team.fire_timer(1);  // resend to 3: refused, 3 is no longer locked
  team.deliver_rounds();
  for (int i = 0; i < 10 && team.node(1).phase() == Phase::swapping; ++i) {
    team.fire_timer(1);
    team.deliver_rounds();
  }
  EXPECT_EQ(team.count(1, EventKind::swap_rolled_back), 1);
  team.run_until_quiet();
  EXPECT_EQ(team.holdings(), TeamConfig::identity_assignment(4));
}

TEST(PaperRollback, LostRollbackLeavesTwoRobotsWithOneRole) {
  TestTeam team(four_robots(Variant::paper_rollback));
  team.initiate(1, paper_swap());
  team.deliver_rounds(3);
  team.drop_all([](const Message& m) { return m.type == MsgType::ack_swap && m.from == 3; });
  team.deliver_rounds();
  while (team.node(1).phase() == Phase::swapping) {
    team.fire_timer(1);
    team.drop_all([](const Message& m) { return m.type == MsgType::abort && m.to == 2; });
    team.deliver_rounds();
  }
  team.run_until_quiet();
  // The initiator is halfback again, robot 2 never heard the roll-back and is halfback too.
  EXPECT_EQ(team.node(1).role(), 1);
  EXPECT_EQ(team.node(2).role(), 1);
  EXPECT_FALSE(team.exclusive());
}

TEST(PaperResend, RestartedInitiatorReusesSequenceNumbers) {
  TestTeam team(four_robots(Variant::paper_resend));
  team.initiate(1, paper_swap());
  const std::uint32_t first = team.node(1).attempt().seq;
  team.run_until_quiet();
  team.crash_and_restart(1);
  const Assignment back = TeamConfig::identity_assignment(4);
  ASSERT_EQ(team.initiate(1, back), Reject::none);
  EXPECT_EQ(team.node(1).attempt().seq, first);
}

}  // namespace
}  // namespace roleswap::testing
