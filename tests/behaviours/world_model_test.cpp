// The world model and perceptual schemas (paper III: perceptual nodes feed the motor schemas).
#include <gtest/gtest.h>

#include "scene.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;
using namespace roleswap::behaviours::testing;

TEST(WorldModel, BallFromEgocentricRangeAndBearing) {
  Scene s(1);
  Perception p = perception_at(Vec2(1.0, 1.0), kPi / 2);
  p.ball.visible = true;
  p.ball.range = 2.0;
  p.ball.bearing = 0.0;  // straight ahead, i.e. +y in the world
  s.world.perceive(p, role::halfback, s.now);
  ASSERT_TRUE(s.world.ball_known());
  EXPECT_TRUE(s.world.ball().isApprox(Vec2(1.0, 3.0)));
  EXPECT_TRUE(perceive::ball(s.world).isApprox(Vec2(2.0, 0.0)));
}

TEST(WorldModel, RememberedBallIsUsedUntilItIsTooOld) {
  Scene s(1);
  Perception p = perception_at(Vec2(0.0, 0.0));
  p.ball.remembered = true;
  p.ball.last_world = Vec2(2.0, 1.0);
  p.ball.age_us = s.params.coordination.ball_memory_us;
  s.world.perceive(p, role::halfback, s.now);
  EXPECT_TRUE(s.world.ball_known());
  EXPECT_FALSE(s.world.ball_visible());
  p.ball.age_us += 1;
  s.world.perceive(p, role::halfback, s.now);
  EXPECT_FALSE(s.world.ball_known());
}

TEST(WorldModel, BadBallRangeCountsAsNotSeenAndBadPoseIsRefused) {
  Scene s(1);
  s.me(Vec2(1.0, 2.0), role::halfback);
  Perception p = perception_at(Vec2(std::nan(""), 0.0));
  p.ball.visible = true;
  p.ball.range = -1.0;
  EXPECT_FALSE(s.world.perceive(p, role::halfback, s.now));
  EXPECT_EQ(s.world.pose().position, Vec2(1.0, 2.0));
  EXPECT_FALSE(s.world.ball_known());
}

TEST(WorldModel, PerceptualSchemasGiveEgocentricGoalsAndTeammates) {
  Scene s(1);
  s.me(Vec2(0.0, 0.0), role::halfback, kPi);  // facing our own goal
  EXPECT_TRUE(perceive::our_goal(s.world, s.params.field).isApprox(Vec2(4.5, 0.0)));
  EXPECT_TRUE(perceive::their_goal(s.world, s.params.field).isApprox(Vec2(-4.5, 0.0)));
  s.mate(2, Vec2(0.0, 1.0), role::floater);
  EXPECT_TRUE(perceive::teammate(s.world, 2).isApprox(Vec2(0.0, -1.0)));
}

TEST(WorldModel, RejectsMessagesFromItselfUnknownRobotsBadValuesAndStaleOnes) {
  Scene s(1);
  s.me(Vec2(0.0, 0.0), role::halfback);
  EXPECT_EQ(s.world.receive(position_of(1, Vec2(0, 0), role::halfback, 5), s.now), Verdict::from_self);
  EXPECT_EQ(s.world.receive(position_of(7, Vec2(0, 0), role::forward, 5), s.now), Verdict::unknown_robot);
  EXPECT_EQ(s.world.receive(position_of(2, Vec2(std::nan(""), 0), role::floater, 5), s.now), Verdict::bad_value);
  EXPECT_EQ(s.world.receive(position_of(2, Vec2(0, 0), 9, 5), s.now), Verdict::bad_value);
  EXPECT_EQ(s.world.receive(have_ball(2, 42, true, 5), s.now), Verdict::bad_value);
  GoalieMessage g{5, 0, static_cast<GoalieAction>(7), Side::left};
  EXPECT_EQ(s.world.receive(g, s.now), Verdict::bad_value);
  EXPECT_EQ(s.world.receive(position_of(2, Vec2(1, 0), role::floater, 10), s.now), Verdict::accepted);
  EXPECT_EQ(s.world.receive(position_of(2, Vec2(2, 0), role::floater, 9), s.now), Verdict::stale);
  EXPECT_EQ(s.world.teammate(2).position, Vec2(1, 0));
}

TEST(WorldModel, ClaimHolderIsTheHighestRankedCurrentClaim) {
  Scene s(0);
  s.me(Vec2(-4.0, 0.0), role::goalie);
  EXPECT_EQ(s.world.claim_holder(), kNoRobot);
  s.claim(3, role::forward);
  s.claim(2, role::floater);
  EXPECT_EQ(s.world.claim_holder(), 2);
  s.claim(1, role::halfback);
  EXPECT_EQ(s.world.claim_holder(), 1);
}

TEST(WorldModel, TeammateInRoleComesFromFreshPositionMessages) {
  Scene s(1);
  s.me(Vec2(0.0, 0.0), role::halfback);
  s.mate(3, Vec2(2.0, 0.0), role::forward);
  EXPECT_EQ(s.world.teammate_in_role(role::forward), 3);
  EXPECT_EQ(s.world.teammate_in_role(role::floater), kNoRobot);
  s.now += s.params.coordination.teammate_timeout_us + 1;
  s.me(Vec2(0.0, 0.0), role::halfback);
  EXPECT_EQ(s.world.teammate_in_role(role::forward), kNoRobot);
}
