// Sections V and VI: teammate avoidance, hierarchical avoidance, ball claiming, homebase selection,
// the floater's sub-role and offensive support.
#include <gtest/gtest.h>

#include "roleswap/behaviours/coordination.hpp"
#include "scene.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;
using roleswap::behaviours::testing::Scene;

// ---- VI.A hierarchical avoidance ----------------------------------------------------------------

TEST(HierarchicalAvoidance, EveryoneAvoidsTheGoalie) {
  for (RoleId me : {role::halfback, role::floater, role::forward}) EXPECT_TRUE(avoids(me, role::goalie, false));
}
TEST(HierarchicalAvoidance, FloaterAvoidsTheHalfback) {
  EXPECT_TRUE(avoids(role::floater, role::halfback, false));
  EXPECT_FALSE(avoids(role::floater, role::forward, false));
}
TEST(HierarchicalAvoidance, ForwardAvoidsHalfbackAndFloater) {
  EXPECT_TRUE(avoids(role::forward, role::halfback, false));
  EXPECT_TRUE(avoids(role::forward, role::floater, false));
}
TEST(HierarchicalAvoidance, HigherRanksDoNotAvoidLowerRanks) {
  EXPECT_FALSE(avoids(role::goalie, role::halfback, false));
  EXPECT_FALSE(avoids(role::halfback, role::floater, false));
  EXPECT_FALSE(avoids(role::halfback, role::forward, false));
}
TEST(HierarchicalAvoidance, EveryoneAvoidsWhoeverHasTheBall) {  // VI.B
  for (RoleId me : {role::goalie, role::halfback, role::floater})
    EXPECT_TRUE(avoids(me, role::forward, true)) << role_name(me);
}
TEST(HierarchicalAvoidance, ARobotWithoutARoleAvoidsEveryoneAndNobodyAvoidsIt) {
  for (RoleId other : {role::goalie, role::halfback, role::floater, role::forward})
    EXPECT_TRUE(avoids(kNoRole, other, false));
  EXPECT_FALSE(avoids(role::forward, kNoRole, false));
}

// ---- V.A teammate avoidance: repulsion in non-critical behaviours, swirl in critical ones --------

TEST(TeammateAvoidance, NonEssentialBehavioursUseLinearRepulsion) {
  Scene s(3);
  s.me(Vec2(0.0, 0.0), role::forward);
  s.mate(1, Vec2(0.8, 0.0), role::halfback);
  const Vec2 v = teammate_avoidance(s.world, role::forward, Essential::no, Vec2(3.0, 0.0), s.params.schema);
  EXPECT_LT(v.x(), 0.0);  // straight away from the halfback
  EXPECT_NEAR(v.y(), 0.0, 1e-12);
}

TEST(TeammateAvoidance, EssentialBehavioursSwirlAroundTowardsTheGoal) {
  Scene s(3);
  s.me(Vec2(0.0, 0.0), role::forward);
  s.mate(1, Vec2(0.8, 0.0), role::halfback);
  const Vec2 left = teammate_avoidance(s.world, role::forward, Essential::yes, Vec2(3.0, 0.5), s.params.schema);
  EXPECT_NEAR(left.x(), 0.0, 1e-12);  // perpendicular: still progressing
  EXPECT_GT(left.y(), 0.0);           // around the side of the goal
  const Vec2 right = teammate_avoidance(s.world, role::forward, Essential::yes, Vec2(3.0, -0.5), s.params.schema);
  EXPECT_LT(right.y(), 0.0);
}

TEST(TeammateAvoidance, AvoidanceIsIncreasedInNonEssentialBehaviours) {  // VI.A
  Scene s(3);
  s.me(Vec2(0.0, 0.0), role::forward);
  s.mate(2, Vec2(0.9, 0.0), role::floater);
  const Vec2 goal(3.0, 0.2);
  const double non_essential = teammate_avoidance(s.world, role::forward, Essential::no, goal, s.params.schema).norm();
  const double essential = teammate_avoidance(s.world, role::forward, Essential::yes, goal, s.params.schema).norm();
  EXPECT_GT(non_essential, essential);
  s.mate(2, Vec2(1.2, 0.0), role::floater);  // past the essential sphere of influence, inside the other
  EXPECT_EQ(teammate_avoidance(s.world, role::forward, Essential::yes, goal, s.params.schema), Vec2::Zero());
  EXPECT_GT(teammate_avoidance(s.world, role::forward, Essential::no, goal, s.params.schema).norm(), 0.0);
}

TEST(TeammateAvoidance, ALowerRankedTeammateIsNotAvoidedUnlessItHasTheBall) {
  Scene s(1);
  s.me(Vec2(0.0, 0.0), role::halfback);
  s.mate(3, Vec2(0.7, 0.0), role::forward);
  EXPECT_EQ(teammate_avoidance(s.world, role::halfback, Essential::no, Vec2(3, 0), s.params.schema), Vec2::Zero());
  s.claim(3, role::forward);
  EXPECT_LT(teammate_avoidance(s.world, role::halfback, Essential::no, Vec2(3, 0), s.params.schema).x(), 0.0);
}

TEST(TeammateAvoidance, ATeammateNotHeardFromIsForgotten) {  // VIII: avoidance depends on position messages
  Scene s(3);
  s.me(Vec2(0.0, 0.0), role::forward);
  s.mate(0, Vec2(0.7, 0.0), role::goalie);
  s.now += s.params.coordination.teammate_timeout_us + 1;
  s.me(Vec2(0.0, 0.0), role::forward);
  EXPECT_EQ(teammate_avoidance(s.world, role::forward, Essential::no, Vec2(3, 0), s.params.schema), Vec2::Zero());
}

// ---- VI.B ball claiming ---------------------------------------------------------------------------------

TEST(BallClaiming, APlayerAcquiringWithinOneMetreClaims) {
  Scene s(3);
  s.me_with_ball(Vec2(1.0, 0.0), role::forward, Vec2(1.9, 0.0));
  EXPECT_TRUE(may_claim(role::forward, true, 0.9, s.world, s.params.coordination));
  EXPECT_TRUE(may_claim(role::forward, true, 1.0, s.world, s.params.coordination));
}
TEST(BallClaiming, NoClaimBeyondOneMetre) {
  Scene s(3);
  s.me_with_ball(Vec2(1.0, 0.0), role::forward, Vec2(2.2, 0.0));
  EXPECT_FALSE(may_claim(role::forward, true, 1.2, s.world, s.params.coordination));
}
TEST(BallClaiming, NoClaimOutsideAnAcquiringBehaviour) {
  Scene s(3);
  s.me_with_ball(Vec2(1.0, 0.0), role::forward, Vec2(1.5, 0.0));
  EXPECT_FALSE(may_claim(role::forward, false, 0.5, s.world, s.params.coordination));
}
TEST(BallClaiming, AHigherRankedClaimTakesTheBallFromALowerRankedPlayer) {
  Scene s(3);  // the forward claims; then the floater claims: the forward loses its claim
  s.me_with_ball(Vec2(1.0, 0.0), role::forward, Vec2(1.5, 0.0));
  EXPECT_TRUE(may_claim(role::forward, true, 0.5, s.world, s.params.coordination));
  s.claim(2, role::floater);
  EXPECT_FALSE(may_claim(role::forward, true, 0.5, s.world, s.params.coordination));
}
TEST(BallClaiming, ALowerRankedClaimDoesNotStopAHigherRankedPlayer) {
  Scene s(1);
  s.me_with_ball(Vec2(-1.0, 0.0), role::halfback, Vec2(-0.5, 0.0));
  s.claim(2, role::floater);
  s.claim(3, role::forward);
  EXPECT_TRUE(may_claim(role::halfback, true, 0.5, s.world, s.params.coordination));
}
TEST(BallClaiming, HierarchyIsGoalieHalfbackFloaterForward) {
  const RoleId order[] = {role::goalie, role::halfback, role::floater, role::forward};
  for (int mine = 0; mine < 4; ++mine)
    for (int theirs = 0; theirs < 4; ++theirs) {
      if (mine == theirs) continue;
      Scene s(static_cast<RobotId>(order[mine]));
      s.me_with_ball(Vec2(-3.5, 0.0), order[mine], Vec2(-3.2, 0.0));
      s.claim(static_cast<RobotId>(order[theirs]), order[theirs]);
      EXPECT_EQ(may_claim(order[mine], true, 0.3, s.world, s.params.coordination), mine < theirs)
          << role_name(order[mine]) << " vs " << role_name(order[theirs]);
    }
}
TEST(BallClaiming, AClaimNotRefreshedLapses) {
  Scene s(3);
  s.me_with_ball(Vec2(1.0, 0.0), role::forward, Vec2(1.5, 0.0));
  s.claim(1, role::halfback);
  s.now += s.params.coordination.claim_timeout_us + 1;
  s.me_with_ball(Vec2(1.0, 0.0), role::forward, Vec2(1.5, 0.0));
  EXPECT_FALSE(s.world.claim_current(1));
  EXPECT_TRUE(may_claim(role::forward, true, 0.5, s.world, s.params.coordination));
}
TEST(BallClaiming, AHaveBallFalseReleasesTheClaim) {
  Scene s(3);
  s.me_with_ball(Vec2(1.0, 0.0), role::forward, Vec2(1.5, 0.0));
  s.claim(1, role::halfback);
  s.now += 10;
  s.claim(1, role::halfback, false);
  EXPECT_TRUE(may_claim(role::forward, true, 0.5, s.world, s.params.coordination));
}
TEST(BallClaiming, ARobotWithoutARoleNeverClaims) {
  Scene s(3);
  s.me_with_ball(Vec2(1.0, 0.0), kNoRole, Vec2(1.5, 0.0));
  EXPECT_FALSE(may_claim(kNoRole, true, 0.5, s.world, s.params.coordination));
}

// ---- V.B homebase selection ------------------------------------------------------------------------------

TEST(HomebaseSelection, HalfbackTakesTheSideOppositeTheGoaliesLastEntry) {
  EXPECT_EQ(halfback_side_after(Side::left, Side::left), Side::right);
  EXPECT_EQ(halfback_side_after(Side::right, Side::right), Side::left);
  EXPECT_EQ(halfback_side_after(Side::centre, Side::right), Side::right);  // centre: no change
}
TEST(HomebaseSelection, HalfbackHomebaseIsHalfwayDownTheDefensiveZone) {
  const Field f{FieldParams{}};
  EXPECT_NEAR(f.halfback_home(Side::left).x(), -f.half_length() / 2, 1e-12);
  EXPECT_GT(f.halfback_home(Side::left).y(), 0.0);
  EXPECT_LT(f.halfback_home(Side::right).y(), 0.0);
}
TEST(HomebaseSelection, ForwardTakesTheNearestOfCentreFarLeftAndFarRightSpots) {
  const Field f{FieldParams{}};
  const auto homes = f.forward_homes();
  EXPECT_EQ(homes[0], Vec2(0.0, 0.0));
  EXPECT_EQ(homes[1], Vec2(2.5, 1.5));
  EXPECT_EQ(homes[2], Vec2(2.5, -1.5));
  EXPECT_EQ(forward_homebase(f, Vec2(-1.0, 0.5)), Vec2(0.0, 0.0));
  EXPECT_EQ(forward_homebase(f, Vec2(3.5, 2.0)), Vec2(2.5, 1.5));
  EXPECT_EQ(forward_homebase(f, Vec2(2.0, -2.0)), Vec2(2.5, -1.5));
}
TEST(HomebaseSelection, FloaterAsHalfbackTakesTheHalfbackHomebaseFarthestFromTheHalfback) {
  const Field f{FieldParams{}};
  EXPECT_EQ(floater_homebase(f, SubRole::halfback, Vec2(-2.0, 1.0), Vec2(-2.0, 1.5), std::nullopt),
            f.halfback_home(Side::right));
  EXPECT_EQ(floater_homebase(f, SubRole::halfback, Vec2(-2.0, -1.0), Vec2(-2.0, -1.5), std::nullopt),
            f.halfback_home(Side::left));
  // Halfback unknown: the nearest to the floater itself.
  EXPECT_EQ(floater_homebase(f, SubRole::halfback, Vec2(-2.0, -1.0), std::nullopt, std::nullopt),
            f.halfback_home(Side::right));
}
TEST(HomebaseSelection, FloaterAsForwardTakesTheNearestForwardHomebaseNotTheForwards) {
  const Field f{FieldParams{}};
  // Floater and forward both nearest to the far-left spot: the floater takes its next nearest.
  const Vec2 h = floater_homebase(f, SubRole::forward, Vec2(2.0, 1.0), std::nullopt, Vec2(2.6, 1.4));
  EXPECT_NE(h, Vec2(2.5, 1.5));
  EXPECT_EQ(h, Vec2(0.0, 0.0));
  // Different nearest spots: simply its own nearest.
  EXPECT_EQ(floater_homebase(f, SubRole::forward, Vec2(2.0, -1.0), std::nullopt, Vec2(2.6, 1.4)), Vec2(2.5, -1.5));
  // Forward unknown: its own nearest.
  EXPECT_EQ(floater_homebase(f, SubRole::forward, Vec2(2.0, 1.0), std::nullopt, std::nullopt), Vec2(2.5, 1.5));
}

// ---- IV the floater's sub-role ------------------------------------------------------------------------------

TEST(FloaterSubRole, ForwardWhenTheBallIsInTheOffensiveZone) {
  const Field f{FieldParams{}};
  EXPECT_EQ(floater_sub_role(f, Vec2(1.0, 0.0), false, std::nullopt, SubRole::halfback), SubRole::forward);
}
TEST(FloaterSubRole, HalfbackWhenTheBallIsInTheDefensiveZone) {
  const Field f{FieldParams{}};
  EXPECT_EQ(floater_sub_role(f, Vec2(-1.0, 0.0), false, std::nullopt, SubRole::forward), SubRole::halfback);
}
TEST(FloaterSubRole, HalfbackWhenTheTrueHalfbackHasTheBallOutsideTheDefensiveZone) {
  const Field f{FieldParams{}};
  EXPECT_EQ(floater_sub_role(f, Vec2(2.0, 0.0), true, Vec2(1.6, 0.0), SubRole::forward), SubRole::halfback);
  // The same halfback with the ball but still in the defensive zone: the ball decides.
  EXPECT_EQ(floater_sub_role(f, Vec2(0.2, 0.0), true, Vec2(-0.3, 0.0), SubRole::halfback), SubRole::forward);
}
TEST(FloaterSubRole, UnknownBallKeepsTheSubRole) {
  const Field f{FieldParams{}};
  EXPECT_EQ(floater_sub_role(f, std::nullopt, false, std::nullopt, SubRole::forward), SubRole::forward);
  EXPECT_EQ(floater_sub_role(f, std::nullopt, false, std::nullopt, SubRole::halfback), SubRole::halfback);
}

// ---- VI.C offensive support ------------------------------------------------------------------------------------

TEST(OffensiveSupport, ForwardSupportsTheFloaterAndTheHalfback) {
  EXPECT_TRUE(supports(role::forward, SubRole::forward, role::floater));
  EXPECT_TRUE(supports(role::forward, SubRole::forward, role::halfback));
  EXPECT_FALSE(supports(role::forward, SubRole::forward, role::goalie));
}
TEST(OffensiveSupport, FloaterSupportsTheForwardWhenPlayingForward) {
  EXPECT_TRUE(supports(role::floater, SubRole::forward, role::forward));
  EXPECT_FALSE(supports(role::floater, SubRole::halfback, role::forward));  // it drops back to defend
  EXPECT_FALSE(supports(role::floater, SubRole::forward, role::halfback));
}
TEST(OffensiveSupport, GoalieAndHalfbackSupportNobody) {
  for (RoleId holder : {role::halfback, role::floater, role::forward}) {
    EXPECT_FALSE(supports(role::goalie, SubRole::halfback, holder));
    EXPECT_FALSE(supports(role::halfback, SubRole::halfback, holder));
  }
}
TEST(OffensiveSupport, SupportPointIsJustBehindAndToOneSideOfTheHolder) {
  const Field f{FieldParams{}};
  const CoordinationParams c;
  // Holder at (1, 0) heading +x; supporter on its left: behind-left.
  EXPECT_TRUE(support_point(f, Vec2(1.0, 0.0), 0.0, Vec2(0.0, 0.5), c).isApprox(Vec2(0.0, 1.0)));
  // Supporter on its right: behind-right.
  EXPECT_TRUE(support_point(f, Vec2(1.0, 0.0), 0.0, Vec2(0.5, -2.0), c).isApprox(Vec2(0.0, -1.0)));
  // Holder heading +y: behind is -y.
  EXPECT_TRUE(support_point(f, Vec2(1.0, 0.0), kPi / 2, Vec2(0.0, 0.0), c).isApprox(Vec2(0.0, -1.0)));
}
TEST(OffensiveSupport, SupportPointStaysOnTheField) {
  const Field f{FieldParams{}};
  const Vec2 p = support_point(f, Vec2(4.3, 2.4), 0.0, Vec2(4.0, 3.0), CoordinationParams{});
  EXPECT_TRUE(f.bounds().contains(p));
}

// ---- VI.C the goalie's penalty-box messages ---------------------------------------------------------------------

TEST(GoalieMessages, LeavingAndEnteringThePenaltyBoxAreReportedWithTheSide) {
  const Field f{FieldParams{}};
  PenaltyBoxWatcher w(f, 0.05);
  EXPECT_FALSE(w.update(Vec2(-4.2, 0.0), 0, 0).has_value());  // starts inside
  EXPECT_FALSE(w.update(Vec2(-3.52, -1.0), 0, 1).has_value()); // on the line: hysteresis
  auto leaving = w.update(Vec2(-3.4, -1.0), 0, 2);
  ASSERT_TRUE(leaving.has_value());
  EXPECT_EQ(leaving->behaviour, GoalieAction::leaving);
  EXPECT_EQ(leaving->side, Side::right);
  EXPECT_FALSE(w.update(Vec2(-3.0, 0.0), 0, 3).has_value());
  auto entering = w.update(Vec2(-3.7, 0.1), 0, 4);
  ASSERT_TRUE(entering.has_value());
  EXPECT_EQ(entering->behaviour, GoalieAction::entering);
  EXPECT_EQ(entering->side, Side::centre);
  EXPECT_EQ(entering->time, 4);
}
