// Dynamic role assignment policies (paper VII.B; II for the utility policy) and their proposals.
#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <array>

#include "roleswap/behaviours/policy.hpp"
#include "roleswap/config.hpp"
#include "scene.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;
using namespace roleswap::behaviours::testing;

namespace {
const Field kField{FieldParams{}};

/// A team of four in the identity assignment at the given positions, seen by `self`.
TeamView view(RobotId self, std::array<Vec2, 4> pos, std::optional<Vec2> ball) {
  TeamView t;
  t.team_size = 4;
  t.self = self;
  t.roles = TeamConfig::identity_assignment(4);
  for (RobotId r = 0; r < 4; ++r) {
    t.known[r] = true;
    t.position[r] = pos[r];
  }
  t.ball_known = ball.has_value();
  t.ball = ball.value_or(Vec2::Zero());
  return t;
}

Assignment assignment(std::array<RoleId, 4> roles) {
  Assignment a;
  for (std::size_t r = 0; r < 4; ++r) a[r] = roles[r];
  return a;
}
}  // namespace

// ---- proposals are always complete and keep the goalie ---------------------------------------------

TEST(ValidProposal, RequiresEveryRoleOnceTheGoalieInPlaceAndAChange) {
  const Assignment now = TeamConfig::identity_assignment(4);
  EXPECT_TRUE(valid_proposal(assignment({0, 3, 1, 2}), now, 4));
  EXPECT_FALSE(valid_proposal(now, now, 4));                        // no change
  EXPECT_FALSE(valid_proposal(assignment({1, 0, 2, 3}), now, 4));  // goalie moved
  EXPECT_FALSE(valid_proposal(assignment({0, 1, 1, 3}), now, 4));  // role twice, one missing
  EXPECT_FALSE(valid_proposal(assignment({0, 1, 2, kNoRole}), now, 4));
  EXPECT_FALSE(valid_proposal(assignment({0, 1, 2, 7}), now, 4));
  Assignment beyond = assignment({0, 3, 1, 2});
  beyond[5] = kNoRole;
  EXPECT_TRUE(valid_proposal(beyond, now, 4));
  beyond[5] = 2;
  EXPECT_FALSE(valid_proposal(beyond, now, 4));
}

// ---- VII.B the paper's case-based policy -----------------------------------------------------------------

TEST(CaseBasedPolicyTest, RotationIsHalfbackToForwardForwardToFloaterFloaterToHalfback) {
  const auto next = paper_rotation(TeamConfig::identity_assignment(4));
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ((*next)[0], role::goalie);
  EXPECT_EQ((*next)[1], role::forward);   // the halfback becomes the forward
  EXPECT_EQ((*next)[3], role::floater);   // the forward becomes the floater
  EXPECT_EQ((*next)[2], role::halfback);  // the floater becomes the halfback
  EXPECT_EQ(check_assignment(soccer_team_config(4), *next), AssignmentError::ok);
}

TEST(CaseBasedPolicyTest, HalfbackLosingTightControlInTheUpperOffensiveHalfTriggersTheSwap) {
  CaseBasedPolicy policy{FieldParams{}};
  const TeamView t = view(1, {Vec2(-4.2, 0), Vec2(3.0, 0.5), Vec2(-2.0, 1.0), Vec2(2.0, -1.0)}, Vec2(3.4, 0.9));
  const auto p = policy.propose({t, role::halfback, true, 0});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(*p, *paper_rotation(t.roles));
}

TEST(CaseBasedPolicyTest, NoSwapInTheLowerHalfOfTheOffensiveZone) {
  CaseBasedPolicy policy{FieldParams{}};
  const TeamView t = view(1, {Vec2(-4.2, 0), Vec2(1.5, 0.5), Vec2(-2.0, 1.0), Vec2(2.0, -1.0)}, Vec2(1.8, 0.5));
  EXPECT_FALSE(policy.propose({t, role::halfback, true, 0}).has_value());
}

TEST(CaseBasedPolicyTest, AWiderTriggerZoneFiresInTheLowerHalfButNeverInTheDefensiveZone) {
  CaseBasedPolicy wide{FieldParams{}, 0.0};
  const TeamView lower = view(1, {Vec2(-4.2, 0), Vec2(1.5, 0.5), Vec2(-2.0, 1.0), Vec2(2.0, -1.0)}, Vec2(1.8, 0.5));
  EXPECT_TRUE(wide.propose({lower, role::halfback, true, 0}).has_value());
  const TeamView own = view(1, {Vec2(-4.2, 0), Vec2(-0.5, 0.5), Vec2(-2.0, 1.0), Vec2(2.0, -1.0)}, Vec2(0.2, 0.5));
  EXPECT_FALSE(wide.propose({own, role::halfback, true, 0}).has_value());
  BehaviourParams bad;
  bad.policy.case_trigger_from = 1.5;
  EXPECT_NE(check_params(bad), nullptr);
}

TEST(CaseBasedPolicyTest, NoSwapWhileTheHalfbackKeepsControl) {
  CaseBasedPolicy policy{FieldParams{}};
  const TeamView t = view(1, {Vec2(-4.2, 0), Vec2(3.0, 0.5), Vec2(-2.0, 1.0), Vec2(2.0, -1.0)}, Vec2(3.2, 0.5));
  EXPECT_FALSE(policy.propose({t, role::halfback, false, 0}).has_value());
}

TEST(CaseBasedPolicyTest, OnlyTheHalfbackInitiates) {
  CaseBasedPolicy policy{FieldParams{}};
  for (RoleId r : {role::goalie, role::floater, role::forward}) {
    const TeamView t = view(r, {Vec2(3.0, 0), Vec2(3.0, 0.5), Vec2(3.0, 1.0), Vec2(3.0, -1.0)}, Vec2(3.4, 0.9));
    EXPECT_FALSE(policy.propose({t, r, true, 0}).has_value()) << role_name(r);
  }
}

TEST(CaseBasedPolicyTest, NoSwapWhenTheBallIsBackInTheDefensiveZone) {
  CaseBasedPolicy policy{FieldParams{}};
  const TeamView t = view(1, {Vec2(-4.2, 0), Vec2(3.0, 0.5), Vec2(-2.0, 1.0), Vec2(2.0, -1.0)}, Vec2(-0.5, 0.0));
  EXPECT_FALSE(policy.propose({t, role::halfback, true, 0}).has_value());
}

TEST(CaseBasedPolicyTest, NoSwapWithoutKnowingWhoPlaysForwardAndFloater) {
  CaseBasedPolicy policy{FieldParams{}};
  TeamView t = view(1, {Vec2(-4.2, 0), Vec2(3.0, 0.5), Vec2(-2.0, 1.0), Vec2(2.0, -1.0)}, Vec2(3.4, 0.9));
  t.known[2] = false;
  EXPECT_FALSE(policy.propose({t, role::halfback, true, 0}).has_value());
}

TEST(CaseBasedPolicyTest, TheControllerProposesTheSwapWhenItsHalfbackLosesTheBallNearTheirGoal) {
  BehaviourParams params;
  params.policy.kind = PolicyKind::case_based;
  Player p(1, Vec2(2.8, 0.3), 0.0, params);
  const CoordinationMessage team[] = {position_of(0, Vec2(-4.2, 0), role::goalie, 1),
                                      position_of(2, Vec2(-2.0, 1.0), role::floater, 1),
                                      position_of(3, Vec2(2.0, -1.0), role::forward, 1)};
  Player& hb = p;
  hb.pose.position = Vec2(-0.5, 0.3);
  EXPECT_EQ(p.step(role::halfback, Vec2(-0.3, 0.3), true, team).state, "push");  // won it in our half
  hb.pose.position = Vec2(2.8, 0.3);  // ...and dribbled it up the field
  EXPECT_EQ(p.step(role::halfback, Vec2(3.0, 0.3), true).state, "dribble");
  EXPECT_FALSE(p.last.proposal.has_value());
  const auto& out = p.step(role::halfback, Vec2(3.6, 0.9), false);  // the opposing goalie took it
  ASSERT_TRUE(out.proposal.has_value());
  EXPECT_EQ((*out.proposal)[1], role::forward);
  EXPECT_EQ((*out.proposal)[2], role::halfback);
  EXPECT_EQ((*out.proposal)[3], role::floater);
  EXPECT_EQ((*out.proposal)[0], role::goalie);
  EXPECT_FALSE(p.step(role::halfback, Vec2(3.6, 0.9)).proposal.has_value());  // once, then cool down
  EXPECT_EQ(p.controller.stats().proposals, 1u);
}

// ---- II utility-based with hysteresis ----------------------------------------------------------------------

TEST(UtilityPolicyTest, ProposesTheBestAssignmentOnceItHasPersisted) {
  PolicyParams pp;
  UtilityPolicy policy{FieldParams{}, SchemaParams{}, pp};
  // The floater (2) is right at the ball, the forward (3) well behind it.
  const TeamView t = view(2, {Vec2(-4.2, 0), Vec2(-2.0, 0.0), Vec2(1.9, 0.0), Vec2(0.3, 0.3)}, Vec2(2.0, 0.0));
  EXPECT_FALSE(policy.propose({t, role::floater, false, 0}).has_value());  // must persist first
  EXPECT_FALSE(policy.propose({t, role::floater, false, pp.utility_dwell_us - 1}).has_value());
  const auto p = policy.propose({t, role::floater, false, pp.utility_dwell_us});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(*p, assignment({role::goalie, role::halfback, role::forward, role::floater}));
}

TEST(UtilityPolicyTest, HysteresisKeepsTheCurrentHolderAgainstASmallAdvantage) {
  UtilityPolicy policy{FieldParams{}, SchemaParams{}, PolicyParams{}};
  // The floater is 0.5 m nearer the ball than the forward: less than the 0.75 bonus.
  const TeamView t = view(2, {Vec2(-4.2, 0), Vec2(-2.0, 0.0), Vec2(1.5, 0.0), Vec2(1.0, 0.0)}, Vec2(2.0, 0.0));
  EXPECT_EQ(policy.best(t), t.roles);
  for (TimeUs now = 0; now < 2'000'000; now += 100'000)
    EXPECT_FALSE(policy.propose({t, role::floater, false, now}).has_value());
}

TEST(UtilityPolicyTest, ACandidateThatChangesRestartsTheDwell) {
  PolicyParams pp;
  UtilityPolicy policy{FieldParams{}, SchemaParams{}, pp};
  const TeamView better = view(2, {Vec2(-4.2, 0), Vec2(-2.0, 0.0), Vec2(1.9, 0.0), Vec2(0.3, 0.3)}, Vec2(2.0, 0.0));
  const TeamView same = view(2, {Vec2(-4.2, 0), Vec2(-2.0, 0.0), Vec2(1.5, 0.0), Vec2(1.0, 0.0)}, Vec2(2.0, 0.0));
  EXPECT_FALSE(policy.propose({better, role::floater, false, 0}).has_value());
  EXPECT_FALSE(policy.propose({same, role::floater, false, pp.utility_dwell_us / 2}).has_value());
  EXPECT_FALSE(policy.propose({better, role::floater, false, pp.utility_dwell_us}).has_value());
  EXPECT_TRUE(policy.propose({better, role::floater, false, 2 * pp.utility_dwell_us}).has_value());
}

TEST(UtilityPolicyTest, OnlyTheDesignatedInitiatorProposes) {
  PolicyParams pp;
  for (RobotId self : {RobotId{1}, RobotId{3}}) {
    UtilityPolicy policy{FieldParams{}, SchemaParams{}, pp};
    const TeamView t = view(self, {Vec2(-4.2, 0), Vec2(-2.0, 0.0), Vec2(1.9, 0.0), Vec2(0.3, 0.3)}, Vec2(2.0, 0.0));
    policy.propose({t, t.roles[self], false, 0});
    EXPECT_FALSE(policy.propose({t, t.roles[self], false, pp.utility_dwell_us}).has_value());
  }
}

// ---- cost-minimising assignment ---------------------------------------------------------------------------

TEST(CostPolicyTest, ProposesTheMinimumDistanceAssignmentWhenItSavesEnough) {
  CostPolicy policy{FieldParams{}, SchemaParams{}, PolicyParams{}};
  // Halfback deep in their half, floater in ours: swapping them saves metres.
  const TeamView t = view(1, {Vec2(-4.2, 0), Vec2(3.0, 0.0), Vec2(-2.0, 0.0), Vec2(1.0, 1.5)}, Vec2(3.3, 0.0));
  const auto e = policy.evaluate(t);
  ASSERT_TRUE(e.has_value());
  EXPECT_LT(e->optimal_cost, e->current_cost - 1.0);
  const auto p = policy.propose({t, role::halfback, false, 0});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ((*p)[0], role::goalie);
  EXPECT_EQ((*p)[1], role::forward);
  EXPECT_EQ((*p)[2], role::halfback);
}

TEST(CostPolicyTest, NoProposalWhenTheSavingIsBelowTheMargin) {
  CostPolicy policy{FieldParams{}, SchemaParams{}, PolicyParams{}};
  const TeamView t = view(1, {Vec2(-4.2, 0), Vec2(-2.0, 0.0), Vec2(0.5, 0.0), Vec2(1.7, 0.0)}, Vec2(2.0, 0.0));
  EXPECT_FALSE(policy.propose({t, role::halfback, false, 0}).has_value());
}

RC_GTEST_PROP(CostPolicyProperties, OptimalCostIsTheBruteForceMinimumAndTheGoalieStays, ()) {
  const auto coord = [] { return *rc::gen::inRange(-4500, 4500) / 1000.0; };
  std::array<Vec2, 4> pos;
  for (auto& p : pos) p = Vec2(coord(), coord() / 2);
  const TeamView t = view(1, pos, Vec2(coord(), coord() / 2));
  CostPolicy policy{FieldParams{}, SchemaParams{}, PolicyParams{}};
  const auto e = policy.evaluate(t);
  RC_ASSERT(e.has_value());
  const auto target = role_positions(t, kField, SchemaParams{});
  std::array<RoleId, 3> roles = {role::halfback, role::floater, role::forward};
  double best = 1e18;
  do {
    double c = 0.0;
    for (std::size_t i = 0; i < 3; ++i) c += (pos[i + 1] - target[roles[i]]).norm();
    best = std::min(best, c);
  } while (std::next_permutation(roles.begin(), roles.end()));
  RC_ASSERT(std::fabs(e->optimal_cost - best) < 1e-9);
  RC_ASSERT(e->optimal[0] == role::goalie);
  if (auto p = policy.propose({t, role::halfback, false, 0})) {
    RC_ASSERT(check_assignment(soccer_team_config(4), *p) == AssignmentError::ok);
  }
}

TEST(MakePolicy, BuildsTheConfiguredPolicy) {
  BehaviourParams p;
  p.policy.kind = PolicyKind::none;
  EXPECT_EQ(make_policy(p), nullptr);
  p.policy.kind = PolicyKind::case_based;
  EXPECT_EQ(make_policy(p)->name(), "case-based");
  p.policy.kind = PolicyKind::utility;
  EXPECT_EQ(make_policy(p)->name(), "utility");
  p.policy.kind = PolicyKind::cost;
  EXPECT_EQ(make_policy(p)->name(), "cost");
}
