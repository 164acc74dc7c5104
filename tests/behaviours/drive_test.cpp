// The differential-drive output (paper III: the Cye is non-holonomic; IV: per-role speeds).
#include <gtest/gtest.h>

#include "roleswap/behaviours/drive.hpp"

using namespace roleswap::behaviours;

TEST(Drive, StraightAheadDrivesAtTheLimitWithoutTurning) {
  const DriveCommand c = follow_vector(Vec2(1.0, 0.0), 0.5, DriveParams{});
  EXPECT_NEAR(c.speed, 0.5, 1e-12);
  EXPECT_NEAR(c.turn_rate, 0.0, 1e-12);
  EXPECT_NEAR(c.left, 0.5, 1e-12);
  EXPECT_NEAR(c.right, 0.5, 1e-12);
}

TEST(Drive, BehindTurnsInPlace) {
  const DriveCommand c = follow_vector(Vec2(-1.0, 0.1), 0.5, DriveParams{});
  EXPECT_EQ(c.speed, 0.0);
  EXPECT_GT(c.turn_rate, 0.0);
  EXPECT_NEAR(c.left, -c.right, 1e-12);
}

TEST(Drive, ALimitAboveTheTopSpeedIsClampedToTheCyeTopSpeed) {
  DriveParams p;
  EXPECT_NEAR(p.top_speed, 0.91, 1e-12);
  const DriveCommand c = follow_vector(Vec2(1.0, 0.0), 5.0, p);
  EXPECT_NEAR(c.speed, 0.91, 1e-12);
}

TEST(Drive, MagnitudeScalesTheSpeed) {
  const DriveCommand c = follow_vector(Vec2(0.4, 0.0), 0.5, DriveParams{});
  EXPECT_NEAR(c.speed, 0.2, 1e-12);
  EXPECT_EQ(follow_vector(Vec2::Zero(), 0.5, DriveParams{}).speed, 0.0);
}

TEST(Drive, TurnTowardsRotatesInPlaceTheShortWay) {
  const DriveCommand c = turn_towards(-0.5, DriveParams{});
  EXPECT_EQ(c.speed, 0.0);
  EXPECT_LT(c.turn_rate, 0.0);
  EXPECT_GT(search_rotation(1, DriveParams{}).turn_rate, 0.0);
  EXPECT_LT(search_rotation(-1, DriveParams{}).turn_rate, 0.0);
}
