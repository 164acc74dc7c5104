// The feature switches of BehaviourParams::features: each collaboration rule of sections V and VI can
// be turned off on its own (experiments compare the 2001 team with the 2000-style one).
#include <gtest/gtest.h>

#include "scene.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;
using namespace roleswap::behaviours::testing;

namespace {

BehaviourParams with(void (*edit)(Features&)) {
  BehaviourParams p;
  edit(p.features);
  return p;
}

bool sends_have_ball(const ControlOutput& out) {
  for (const auto& m : out.messages)
    if (const auto* hb = std::get_if<HaveBallMessage>(&m); hb && hb->have_ball) return true;
  return false;
}

}  // namespace

TEST(Features, BallClaimingOffNeverClaims) {
  for (bool on : {true, false}) {
    BehaviourParams p;
    p.features.ball_claiming = on;
    Player fwd(3, Vec2(1.0, 0.0), 0.0, p);
    bool claimed = false, sent = false;
    for (int i = 0; i < 5; ++i) {
      const ControlOutput& out = fwd.step(role::forward, Vec2(1.5, 0.0));
      claimed = claimed || out.claims_ball;
      sent = sent || sends_have_ball(out);
    }
    EXPECT_EQ(claimed, on);
    EXPECT_EQ(sent, on);
  }
}

TEST(Features, TeammateAvoidanceOffIgnoresTeammates) {
  for (bool on : {true, false}) {
    BehaviourParams p;
    p.features.teammate_avoidance = on;
    Player fwd(3, Vec2(0.0, 0.0), 0.0, p);
    const CoordinationMessage near[] = {position_of(0, Vec2(0.3, 0.0), role::goalie, fwd.now)};
    fwd.step(role::forward, std::nullopt, false, near);
    const ControlOutput& out = fwd.step(role::forward);
    if (on)
      EXPECT_GT(out.desired.norm(), 0.3);  // backs off from the goalie
    else
      EXPECT_LT(out.desired.norm(), 1e-9);
  }
}

TEST(Features, FlatAvoidanceMakesTheGoalieAvoidAForward) {
  for (bool hierarchical : {true, false}) {
    const BehaviourParams p = with(hierarchical ? +[](Features&) {} : +[](Features& f) { f.hierarchical_avoidance = false; });
    Player goalie(0, Vec2(-4.2, 0.0), 0.0, p);
    const CoordinationMessage near[] = {position_of(3, Vec2(-3.9, 0.0), role::forward, goalie.now)};
    goalie.step(role::goalie, std::nullopt, false, near);
    const ControlOutput& out = goalie.step(role::goalie);
    if (hierarchical)
      EXPECT_LT(out.desired.norm(), 1e-9);  // the goalie outranks the forward: it does not give way
    else
      EXPECT_GT(out.desired.norm(), 0.3);
  }
}

TEST(Features, GoalieSupportOffKeepsTheHalfbackPlaying) {
  for (bool on : {true, false}) {
    BehaviourParams p;
    p.features.goalie_support = on;
    Player half(1, Vec2(-2.0, 1.0), 0.0, p);
    half.step(role::halfback);
    const CoordinationMessage leaving[] = {GoalieMessage{half.now, 0, GoalieAction::leaving, Side::left}};
    half.step(role::halfback, std::nullopt, false, leaving);
    EXPECT_EQ(half.controller.goalie_support().active(), on);
  }
}

TEST(Features, OffensiveSupportOffDoesNotFollowTheBallHolder) {
  for (bool on : {true, false}) {
    BehaviourParams p;
    p.features.offensive_support = on;
    Player fwd(3, Vec2(1.0, 1.5), 0.0, p);
    for (int i = 0; i < 3; ++i) {
      const CoordinationMessage msgs[] = {position_of(1, Vec2(2.0, 0.0), role::halfback, fwd.now),
                                          have_ball(1, role::halfback, true, fwd.now)};
      fwd.step(role::forward, Vec2(2.3, 0.0), false, msgs);
    }
    EXPECT_EQ(fwd.controller.play_state() == PlayState::support, on);
  }
}
