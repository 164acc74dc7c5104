// The controller as a whole: its interface, bad input, the neutral behaviour, determinism and the
// no-allocation-per-step guarantee.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <stdexcept>

#include "scene.hpp"

// GCC cannot see that our operator new and delete pair malloc with free.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// Counts heap allocations while `counting` is set (replaces the global operator new for this binary).
namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace
void* operator new(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace roleswap;
using namespace roleswap::behaviours;
using namespace roleswap::behaviours::testing;

TEST(Controller, RefusesBadParametersAndRobotIds) {
  BehaviourParams p;
  EXPECT_THROW(RobotController(p, 4, 1), std::invalid_argument);
  p.team_size = 2;
  EXPECT_THROW(RobotController(p, 0, 1), std::invalid_argument);
  p = BehaviourParams{};
  p.drive.wheel_base = -1.0;
  try {
    RobotController c(p, 0, 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("drive"), std::string::npos);
  }
}

TEST(Controller, SendsPositionMessagesWithItsRoleAtTheConfiguredRate) {
  Player p(2, Vec2(-1.0, 0.5), 0.3);
  int positions = 0;
  for (int i = 0; i < 20; ++i) {  // 1 s at 20 Hz
    for (const auto& m : p.step(role::floater, std::nullopt, false, {}, 50'000).messages)
      if (const auto* pm = std::get_if<PositionMessage>(&m)) {
        ++positions;
        EXPECT_EQ(pm->robot, 2);
        EXPECT_EQ(pm->role, role::floater);
        EXPECT_EQ(pm->position, Vec2(-1.0, 0.5));
        EXPECT_DOUBLE_EQ(pm->heading, 0.3);
      }
  }
  EXPECT_EQ(positions, 10);  // every 100 ms
}

TEST(Controller, CountsAndIgnoresMalformedMessages) {
  Player p(1, Vec2(-1.0, 0.0));
  const CoordinationMessage bad[] = {
      position_of(1, Vec2(0, 0), role::halfback, 1),                   // from itself
      position_of(9, Vec2(0, 0), role::forward, 1),                    // outside the team
      position_of(2, Vec2(std::nan(""), 0), role::floater, 1),         // not finite
      have_ball(3, 77, true, 1),                                       // role out of range
      GoalieMessage{1, 0, GoalieAction::leaving, static_cast<Side>(9)} // unknown side
  };
  const auto& out = p.step(role::halfback, std::nullopt, false, bad);
  EXPECT_EQ(out.state, "search");  // nothing changed
  EXPECT_EQ(p.controller.stats().messages_rejected, 5u);
  EXPECT_EQ(p.controller.stats().messages_accepted, 0u);
  EXPECT_EQ(p.controller.stats().rejected_by_reason[static_cast<int>(Verdict::bad_value)], 3u);
}

TEST(Controller, AGoalieMessageFromAKnownNonGoalieIsRefused) {
  Player p(1, Vec2(-2.0, 1.0));
  const CoordinationMessage msgs[] = {position_of(3, Vec2(2.0, 0), role::forward, 1),
                                      GoalieMessage{2, 3, GoalieAction::leaving, Side::left}};
  EXPECT_EQ(p.step(role::halfback, std::nullopt, false, msgs).state, "search");
  EXPECT_EQ(p.controller.stats().messages_rejected, 1u);
}

TEST(Controller, ARefusedPoseKeepsThePreviousEstimateAndIsCounted) {
  Player p(3, Vec2(1.0, 0.0));
  p.step(role::forward);
  p.pose.position = Vec2(std::nan(""), 0.0);
  p.step(role::forward);
  EXPECT_EQ(p.controller.stats().bad_perception, 1u);
  EXPECT_EQ(p.controller.world().pose().position, Vec2(1.0, 0.0));
}

// ---- the neutral behaviour of a robot without a role ------------------------------------------------

TEST(NeutralBehaviour, BacksOffTowardsOurHalfSlowlyAndNeverClaimsTheBall) {
  Player p(2, Vec2(2.0, 0.0));
  const auto& out = p.step(kNoRole, Vec2(2.4, 0.0));  // the ball right in front of it
  EXPECT_EQ(out.state, "neutral");
  EXPECT_FALSE(out.claims_ball);
  EXPECT_LT(out.desired.x(), 0.0);  // away from the ball and towards our half
  EXPECT_LE(out.drive.speed, p.params.speeds.neutral + 1e-9);
  for (const auto& m : out.messages) EXPECT_FALSE(std::holds_alternative<HaveBallMessage>(m));
  EXPECT_EQ(out.playing_as, kNoRole);
  EXPECT_FALSE(out.proposal.has_value());
}

TEST(NeutralBehaviour, HoldsPositionInOurHalfAwayFromEveryone) {
  Player p(2, Vec2(-1.5, 1.0));
  const auto& out = p.step(kNoRole);
  EXPECT_EQ(out.state, "neutral");
  EXPECT_EQ(out.drive.speed, 0.0);
  EXPECT_EQ(out.drive.turn_rate, 0.0);
}

TEST(NeutralBehaviour, AvoidsEveryTeammateWhateverItsRole) {
  Player p(2, Vec2(-1.5, 1.0));
  const CoordinationMessage msgs[] = {position_of(3, Vec2(-1.0, 1.0), role::forward, 1)};
  const auto& out = p.step(kNoRole, std::nullopt, false, msgs);
  EXPECT_LT(out.desired.x(), 0.0);  // away from even the forward, the lowest rank
}

TEST(NeutralBehaviour, LeavesOurPenaltyBox) {
  Player p(2, Vec2(-4.0, 0.5));
  EXPECT_GT(p.step(kNoRole).desired.x(), 0.0);
}

TEST(NeutralBehaviour, LosingTheRoleWhileClaimingReleasesTheClaim) {
  Player p(3, Vec2(1.0, 0.0));
  ASSERT_TRUE(p.step(role::forward, Vec2(1.5, 0.0)).claims_ball);
  const auto& out = p.step(kNoRole, Vec2(1.5, 0.0));
  EXPECT_FALSE(out.claims_ball);
  bool released = false;
  for (const auto& m : out.messages)
    if (const auto* h = std::get_if<HaveBallMessage>(&m)) released = !h->have_ball;
  EXPECT_TRUE(released);
}

TEST(NeutralBehaviour, AnInvalidRoleIdIsPlayedAsNoRoleAndCounted) {
  Player p(2, Vec2(-1.5, 1.0));
  EXPECT_EQ(p.step(9).state, "neutral");
  EXPECT_EQ(p.controller.stats().bad_role, 1u);
}

TEST(Controller, ANewRoleTakesEffectAtTheNextStep) {  // VII.A: after the swap, play the new role
  Player p(1, Vec2(3.0, 0.0));
  EXPECT_EQ(p.step(role::halfback, Vec2(3.5, 0.0)).state, "track");   // not the halfback's zone
  EXPECT_EQ(p.step(role::forward, Vec2(3.5, 0.0)).state, "acquire");  // the forward's
}

TEST(Controller, SameSeedSameInputsSameOutputs) {
  Player a(3, Vec2(3.0, 2.0)), b(3, Vec2(3.0, 2.0));
  for (int i = 0; i < 300; ++i) {
    const std::optional<Vec2> ball = (i / 50) % 2 ? std::optional<Vec2>(Vec2(1.0, 0.5)) : std::nullopt;
    a.drive(role::forward, ball);
    b.drive(role::forward, ball);
    ASSERT_EQ(a.last.drive.left, b.last.drive.left);
    ASSERT_EQ(a.last.drive.right, b.last.drive.right);
    ASSERT_EQ(a.last.state, b.last.state);
  }
}

TEST(Controller, NoAllocationPerStep) {
  BehaviourParams params;
  params.policy.kind = PolicyKind::cost;
  std::array<RobotController, 4> team = {RobotController(params, 0, 1), RobotController(params, 1, 2),
                                         RobotController(params, 2, 3), RobotController(params, 3, 4)};
  std::array<Pose, 4> poses = {Pose{Vec2(-4.2, 0), 0}, Pose{Vec2(-2, 1), 0}, Pose{Vec2(-0.5, -1), 0}, Pose{Vec2(1.5, 0.5), 0}};
  std::array<CoordinationMessage, 16> inbox{};
  std::size_t in_count = 0;
  const Vec2 ball(0.5, 0.2);
  counting = true;
  allocations = 0;
  for (int t = 0; t < 400; ++t) {
    std::array<CoordinationMessage, 16> next{};
    std::size_t next_count = 0;
    for (RobotId r = 0; r < 4; ++r) {
      const Perception p = seeing_ball(poses[r].position, poses[r].heading, ball, false);
      const auto out = team[r].step(p, r, std::span<const CoordinationMessage>(inbox.data(), in_count), 1'000'000 + t * 50'000);
      for (const auto& m : out.messages)
        if (next_count < next.size()) next[next_count++] = m;
      integrate(poses[r], out.drive, 0.05);
    }
    inbox = next;
    in_count = next_count;
  }
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
}
