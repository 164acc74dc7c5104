// Each motor schema alone (paper III: Clay's perceptual and motor schemas, weighted superposition).
#include <gtest/gtest.h>

#include "roleswap/behaviours/schemas.hpp"

using namespace roleswap::behaviours;

TEST(MoveTo, IsAUnitVectorTowardsTheGoal) {
  const Vec2 v = move_to(Vec2(3.0, 4.0));
  EXPECT_NEAR(v.norm(), 1.0, 1e-12);
  EXPECT_NEAR(v.x(), 0.6, 1e-12);
  EXPECT_NEAR(v.y(), 0.8, 1e-12);
  EXPECT_EQ(move_to(Vec2::Zero()), Vec2::Zero());
}

TEST(LinearAttraction, RisesLinearlyInsideTheControlledZone) {
  EXPECT_EQ(linear_attraction(Vec2(0.1, 0.0), 0.2, 1.0), Vec2::Zero());        // dead zone
  EXPECT_NEAR(linear_attraction(Vec2(0.6, 0.0), 0.2, 1.0).x(), 0.5, 1e-12);   // halfway
  EXPECT_NEAR(linear_attraction(Vec2(0.0, 5.0), 0.2, 1.0).y(), 1.0, 1e-12);   // beyond: full
}

TEST(LinearRepulsion, PointsAwayAndFadesToZeroAtTheSphereOfInfluence) {
  const Vec2 near = linear_repulsion(Vec2(0.3, 0.0), 0.5, 1.5);
  EXPECT_NEAR(near.x(), -1.0, 1e-12);  // inside the safety radius: full strength, straight away
  const Vec2 mid = linear_repulsion(Vec2(0.0, 1.0), 0.5, 1.5);
  EXPECT_NEAR(mid.y(), -0.5, 1e-12);
  EXPECT_EQ(linear_repulsion(Vec2(1.6, 0.0), 0.5, 1.5), Vec2::Zero());
  EXPECT_NEAR(linear_repulsion(Vec2::Zero(), 0.5, 1.5).x(), -1.0, 1e-12);  // on top: straight back
}

// Paper V.A: the swirl goes around a teammate towards the goal (e.g. the ball).
TEST(Swirl, TurnsLeftWhenTheGoalIsLeftOfTheObstacle) {
  const Vec2 obstacle(1.0, 0.0), goal(3.0, 0.5);
  EXPECT_EQ(swirl_direction(obstacle, goal), 1);
  const Vec2 v = swirl(obstacle, goal, 0.5, 2.0);
  EXPECT_NEAR(v.x(), 0.0, 1e-12);
  EXPECT_GT(v.y(), 0.0);
}

TEST(Swirl, TurnsRightWhenTheGoalIsRightOfTheObstacle) {
  const Vec2 obstacle(1.0, 0.0), goal(3.0, -0.5);
  EXPECT_EQ(swirl_direction(obstacle, goal), -1);
  EXPECT_LT(swirl(obstacle, goal, 0.5, 2.0).y(), 0.0);
}

TEST(Swirl, GoesLeftWhenTheGoalIsStraightBehindTheObstacle) {
  EXPECT_EQ(swirl_direction(Vec2(1.0, 0.0), Vec2(2.0, 0.0)), 1);
  EXPECT_GT(swirl(Vec2(1.0, 0.0), Vec2(2.0, 0.0), 0.5, 2.0).y(), 0.0);
}

TEST(Swirl, IsZeroBeyondTheSphereOfInfluence) {
  EXPECT_EQ(swirl(Vec2(2.5, 0.0), Vec2(5.0, 1.0), 0.5, 2.0), Vec2::Zero());
}

TEST(Noise, IsAUnitVectorHeldForItsPeriodAndReplaysFromTheSeed) {
  NoiseSchema a(42, 1000), b(42, 1000), c(43, 1000);
  const Vec2 a0 = a.sample(0);
  EXPECT_NEAR(a0.norm(), 1.0, 1e-12);
  EXPECT_EQ(a.sample(999), a0);  // held
  const Vec2 a1 = a.sample(1000);
  EXPECT_NE(a1, a0);             // redrawn
  EXPECT_EQ(b.sample(0), a0);    // same seed, same sequence
  EXPECT_EQ(b.sample(1000), a1);
  EXPECT_NE(c.sample(0), a0);
}

TEST(Superposition, IsTheWeightedSum) {
  const Weighted terms[] = {{Vec2(1.0, 0.0), 2.0}, {Vec2(0.0, 1.0), 0.5}, {Vec2(-1.0, -1.0), 1.0}};
  const Vec2 s = superpose(terms);
  EXPECT_NEAR(s.x(), 1.0, 1e-12);
  EXPECT_NEAR(s.y(), -0.5, 1e-12);
}

TEST(Assemblage, SumsItsTermsAndRefusesBeyondCapacity) {
  Assemblage a;
  for (std::size_t i = 0; i < Assemblage::kCapacity; ++i) EXPECT_TRUE(a.add(Vec2(1.0, 0.0), 1.0));
  EXPECT_FALSE(a.add(Vec2(1.0, 0.0), 1.0));
  EXPECT_NEAR(a.sum().x(), static_cast<double>(Assemblage::kCapacity), 1e-12);
  a.clear();
  EXPECT_EQ(a.sum(), Vec2::Zero());
}

TEST(ClampNorm, ShortensOnlyLongVectors) {
  EXPECT_NEAR(clamp_norm(Vec2(3.0, 4.0), 1.0).norm(), 1.0, 1e-12);
  EXPECT_EQ(clamp_norm(Vec2(0.3, 0.4), 1.0), Vec2(0.3, 0.4));
}
