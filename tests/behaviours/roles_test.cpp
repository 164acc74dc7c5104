// Section IV (the four roles) and the role-level consequences of V and VI, on constructed
// situations driven through the controller.
#include <gtest/gtest.h>

#include <vector>

#include "scene.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;
using namespace roleswap::behaviours::testing;

namespace {
const Field kField{FieldParams{}};
}

// ---- IV: the core behaviour shared by every role ----------------------------------------------------

TEST(CoreBehaviour, SearchesByRotatingInPlaceWhenTheBallIsUnknown) {
  for (RoleId r : {role::goalie, role::halfback, role::floater, role::forward}) {
    Player p(r, r == role::goalie ? kField.goalie_home() : Vec2(-1.0, 0.5));
    const auto& out = p.step(r);
    EXPECT_EQ(out.state, "search") << role_name(r);
    EXPECT_EQ(out.drive.speed, 0.0);
    EXPECT_NE(out.drive.turn_rate, 0.0);
  }
}

TEST(CoreBehaviour, TracksTheBallOutsideItsDangerZone) {
  Player p(3, Vec2(1.0, 0.0));
  const auto& out = p.step(role::forward, Vec2(-2.0, 1.0));  // ball in our half: not the forward's
  EXPECT_EQ(out.state, "track");
  EXPECT_EQ(out.drive.speed, 0.0);
  EXPECT_GT(out.drive.turn_rate, 0.0);  // turning to face it (it is behind-left)
}

TEST(CoreBehaviour, AcquiresTheBallWhenItEntersTheDangerZone) {
  Player p(3, Vec2(1.0, 0.0));
  EXPECT_EQ(p.step(role::forward, Vec2(-0.5, 0.0)).state, "track");
  EXPECT_EQ(p.step(role::forward, Vec2(0.5, 0.0)).state, "acquire");
}

TEST(CoreBehaviour, DangerZonesExtendPastTheFieldLines) {  // Fig. 2: localisation errors
  Player p(3, Vec2(3.5, 1.5));
  EXPECT_EQ(p.step(role::forward, Vec2(4.6, 2.6)).state, "acquire");
}

TEST(CoreBehaviour, AcquireLinesUpBehindTheBallFacingTheirGoal) {
  // The forward starts on the goal side of the ball; it must go round and end up behind it.
  Player p(3, Vec2(3.0, 0.4), kPi);
  const Vec2 ball(2.0, 0.0);
  bool lined_up = false;
  for (int i = 0; i < 600 && !lined_up; ++i) {
    p.drive(role::forward, ball);
    ASSERT_EQ(p.last.state, "acquire");
    const Vec2 to_ball = ball - p.pose.position;
    const Vec2 to_goal = kField.their_goal() - ball;
    const double angle = std::acos(to_ball.normalized().dot(to_goal.normalized()));
    const double facing = std::fabs(wrap_angle(std::atan2(to_ball.y(), to_ball.x()) - p.pose.heading));
    lined_up = to_ball.norm() < 0.5 && angle < 0.5 && facing < 0.3;
    ASSERT_GT((p.pose.position - ball).norm(), 0.1) << "drove through the ball at step " << i;
  }
  EXPECT_TRUE(lined_up);
  EXPECT_LT(p.pose.position.x(), ball.x());
  EXPECT_LT(std::fabs(wrap_angle(p.pose.heading)), 0.8);  // facing their goal
}

TEST(CoreBehaviour, ReturnsToItsHomebaseAfterSearchingTooLong) {
  Player p(3, Vec2(1.9, -1.2));
  const TimeUs dt = 100'000;
  const int steps = static_cast<int>(p.params.coordination.search_timeout_us / dt);
  for (int i = 0; i < steps; ++i) EXPECT_EQ(p.step(role::forward, std::nullopt, false, {}, dt).state, "search");
  p.step(role::forward, std::nullopt, false, {}, dt);
  EXPECT_EQ(p.step(role::forward, std::nullopt, false, {}, dt).state, "return_home");
  EXPECT_EQ(p.controller.homebase(), Vec2(2.5, -1.5));  // the nearest forward homebase
  for (int i = 0; i < 400 && p.last.state == "return_home"; ++i) p.drive(role::forward, std::nullopt, false, {}, dt);
  EXPECT_EQ(p.last.state, "search");  // home: search again
  EXPECT_LT((p.pose.position - Vec2(2.5, -1.5)).norm(), p.params.schema.home_tolerance + 1e-9);
}

// ---- IV: speeds -------------------------------------------------------------------------------------------

TEST(RoleSpeedsTest, GoalieIsTheFastest) {
  const SpeedParams s;
  for (const RoleSpeeds* other : {&s.halfback, &s.forward})
    for (double v : {other->travel, other->acquire, other->dribble}) {
      EXPECT_GT(s.goalie.acquire, v);
      EXPECT_GT(s.goalie.dribble, v);
    }
  EXPECT_LE(s.goalie.dribble, DriveParams{}.top_speed);
}

TEST(RoleSpeedsTest, HalfbackIsSlowerAcquiringAndFasterWithTheBallInItsScoop) {
  Player p(1, Vec2(-2.0, 0.0));
  const auto& acquiring = p.step(role::halfback, Vec2(-1.5, 0.0));  // dead ahead, lined up
  ASSERT_EQ(acquiring.state, "acquire");
  EXPECT_NEAR(acquiring.drive.speed, p.params.speeds.halfback.acquire, 1e-9);
  const auto& pushing = p.step(role::halfback, Vec2(-1.8, 0.0), true);
  ASSERT_EQ(pushing.state, "push");
  EXPECT_NEAR(pushing.drive.speed, p.params.speeds.halfback.dribble, 1e-9);
  EXPECT_GT(p.params.speeds.halfback.dribble, p.params.speeds.halfback.acquire);
}

TEST(RoleSpeedsTest, ForwardIsTheSlowestAcquiringAndDribbling) {
  const SpeedParams s;
  for (const RoleSpeeds* other : {&s.goalie, &s.halfback}) {
    EXPECT_LT(s.forward.acquire, other->acquire);
    EXPECT_LT(s.forward.dribble, other->dribble);
  }
  Player p(3, Vec2(1.0, 0.0));
  EXPECT_NEAR(p.step(role::forward, Vec2(1.5, 0.0)).drive.speed, s.forward.acquire, 1e-9);
  EXPECT_NEAR(p.step(role::forward, Vec2(1.2, 0.0), true).drive.speed, s.forward.dribble, 1e-9);
}

// ---- IV: the goalie ----------------------------------------------------------------------------------------

TEST(Goalie, PushesTheBallToItsZoneBoundaryThenReturnsHome) {
  Player p(0, Vec2(-4.0, 0.0));
  EXPECT_EQ(p.step(role::goalie, Vec2(-3.6, 0.0)).state, "acquire");
  EXPECT_EQ(p.step(role::goalie, Vec2(-3.8, 0.0), true).state, "push");
  EXPECT_NEAR(p.last.drive.speed, p.params.speeds.goalie.dribble, 1e-9);
  p.pose.position = Vec2(-3.2, 0.0);
  EXPECT_EQ(p.step(role::goalie, Vec2(-3.05, 0.0), true).state, "push");  // not yet at the boundary
  p.pose.position = Vec2(-3.1, 0.0);
  EXPECT_EQ(p.step(role::goalie, Vec2(-2.9, 0.0), true).state, "return_home");  // ball past the boundary
  EXPECT_EQ(p.controller.homebase(), kField.goalie_home());
}

TEST(Goalie, HomebaseIsAlwaysTheCentreOfTheGoal) {
  Player p(0, Vec2(-2.5, 1.5));
  p.step(role::goalie, Vec2(3.0, 0.0));
  EXPECT_EQ(p.last.state, "return_home");
  EXPECT_EQ(p.controller.homebase(), kField.goalie_home());
}

TEST(Goalie, AnnouncesLeavingAndEnteringThePenaltyBoxWithTheSide) {
  Player p(0, kField.goalie_home());
  p.step(role::goalie);
  p.pose.position = Vec2(-3.3, 1.0);  // out on the left
  const auto& out = p.step(role::goalie, Vec2(-3.0, 1.0));
  bool saw = false;
  for (const auto& m : out.messages)
    if (const auto* g = std::get_if<GoalieMessage>(&m)) {
      saw = true;
      EXPECT_EQ(g->behaviour, GoalieAction::leaving);
      EXPECT_EQ(g->side, Side::left);
      EXPECT_EQ(g->robot, 0);
    }
  EXPECT_TRUE(saw);
  p.pose.position = Vec2(-4.0, -1.0);
  saw = false;
  for (const auto& m : p.step(role::goalie).messages)
    if (const auto* g = std::get_if<GoalieMessage>(&m)) {
      saw = true;
      EXPECT_EQ(g->behaviour, GoalieAction::entering);
      EXPECT_EQ(g->side, Side::right);
    }
  EXPECT_TRUE(saw);
}

// ---- IV: the halfback ---------------------------------------------------------------------------------------

TEST(Halfback, PushesToItsZoneBoundaryAndKeepsGoingWhileTheBallIsInItsScoop) {
  Player p(1, Vec2(-0.6, 0.0));
  EXPECT_EQ(p.step(role::halfback, Vec2(-0.4, 0.0), true).state, "push");
  p.pose.position = Vec2(0.1, 0.0);  // past the defensive zone boundary, still in the scoop
  EXPECT_EQ(p.step(role::halfback, Vec2(0.3, 0.0), true).state, "dribble");
  p.pose.position = Vec2(2.0, 0.0);
  EXPECT_EQ(p.step(role::halfback, Vec2(2.2, 0.0), true).state, "dribble");
  EXPECT_EQ(p.step(role::halfback, Vec2(2.6, 0.3), false).state, "return_home");  // lost control
  EXPECT_EQ(p.controller.homebase().x(), -kField.half_length() / 2);
}

TEST(Halfback, ReturnsHomeWhenItReachesTheBoundaryWithoutTheBallInItsScoop) {
  Player p(1, Vec2(-0.6, 0.0));
  EXPECT_EQ(p.step(role::halfback, Vec2(-0.4, 0.0), true).state, "push");
  p.pose.position = Vec2(0.1, 0.0);
  EXPECT_EQ(p.step(role::halfback, Vec2(0.5, 0.0), false).state, "return_home");
}

TEST(Halfback, HomebaseSideIsOppositeTheGoaliesLastEntry) {
  Player p(1, Vec2(-2.0, 1.0));
  p.step(role::halfback);
  EXPECT_EQ(p.controller.halfback_side(), Side::left);  // starts on its own side
  const CoordinationMessage enter_left[] = {GoalieMessage{5, 0, GoalieAction::entering, Side::left}};
  p.step(role::halfback, std::nullopt, false, enter_left);
  EXPECT_EQ(p.controller.halfback_side(), Side::right);
  EXPECT_EQ(p.controller.homebase(), kField.halfback_home(Side::right));
}

// ---- VI.C goalie support through the controller (Fig. 4) ------------------------------------------------------

TEST(GoalieSupportPlay, GoalieLeavingPutsTheHalfbackIntoGoalieSupportAndEnteringSendsItHome) {
  Player p(1, Vec2(-3.0, 0.5));
  const CoordinationMessage pos[] = {position_of(0, Vec2(-3.3, -1.0), role::goalie, 1)};
  p.step(role::halfback, std::nullopt, false, pos);
  const CoordinationMessage leave[] = {GoalieMessage{10, 0, GoalieAction::leaving, Side::right}};
  EXPECT_EQ(p.step(role::halfback, std::nullopt, false, leave).state, "goalie_support.to_entry");
  EXPECT_EQ(p.controller.goalie_support().entry_side(), Side::left);
  const CoordinationMessage enter[] = {GoalieMessage{20, 0, GoalieAction::entering, Side::left}};
  EXPECT_EQ(p.step(role::halfback, std::nullopt, false, enter).state, "return_home");
  EXPECT_EQ(p.controller.homebase(), kField.halfback_home(Side::right));  // opposite the entry side
}

TEST(GoalieSupportPlay, TheFloaterAndForwardIgnoreGoalieMessages) {
  for (RoleId r : {role::floater, role::forward}) {
    Player p(r, Vec2(-1.0, 0.0));
    const CoordinationMessage leave[] = {GoalieMessage{10, 0, GoalieAction::leaving, Side::right}};
    EXPECT_EQ(p.step(r, std::nullopt, false, leave).state, "search");
  }
}

TEST(GoalieSupportPlay, HalfbackCrossesThePenaltyBoxInUnderTenSecondsAndGuardsInFrontOfIt) {
  Player p(1, kField.halfback_home(Side::left));
  const CoordinationMessage leave[] = {GoalieMessage{10, 0, GoalieAction::leaving, Side::left}};
  p.drive(role::halfback, std::nullopt, false, leave);
  const Rect box = kField.penalty_box();
  TimeUs in_box = 0, longest = 0;
  bool entered = false;
  std::vector<std::string_view> states;
  for (int i = 0; i < 1200; ++i) {  // 60 s at 20 Hz at most
    p.drive(role::halfback);
    if (states.empty() || states.back() != p.last.state) states.push_back(p.last.state);
    if (box.contains(p.pose.position)) {
      entered = true;
      in_box += 50'000;
      longest = std::max(longest, in_box);
    } else {
      in_box = 0;
    }
    if (p.last.state == "goalie_support.guarding" && !box.contains(p.pose.position)) break;
  }
  EXPECT_TRUE(entered);  // it went into the goal...
  EXPECT_LT(longest, 10'000'000);  // ...and through the box in under the 10 s the rules allow
  ASSERT_GE(states.size(), 3u);
  EXPECT_EQ(states[0], "goalie_support.to_entry");
  EXPECT_EQ(states[1], "goalie_support.crossing");
  EXPECT_EQ(states.back(), "goalie_support.guarding");
  EXPECT_LT((p.pose.position - p.controller.goalie_support().guard_point()).norm(), 0.5);
}

TEST(GoalieSupportPlay, GuardingHalfbackInterceptsABallInTheGoaliesZone) {
  Player p(1, Vec2(-3.0, 0.0));
  const CoordinationMessage leave[] = {GoalieMessage{10, 0, GoalieAction::leaving, Side::left}};
  p.step(role::halfback, std::nullopt, false, leave);
  for (int i = 0; i < 400 && p.last.state != "goalie_support.guarding"; ++i) p.drive(role::halfback);
  ASSERT_EQ(p.last.state, "goalie_support.guarding");
  EXPECT_EQ(p.step(role::halfback, Vec2(-3.6, 0.8)).state, "goalie_support.intercepting");
  EXPECT_TRUE(p.last.claims_ball || (p.pose.position - Vec2(-3.6, 0.8)).norm() > 1.0);
  EXPECT_EQ(p.step(role::halfback, Vec2(-1.0, 0.8)).state, "goalie_support.guarding");
}

// ---- IV: the floater's two sub-roles ---------------------------------------------------------------------------

TEST(Floater, PlaysForwardWhenTheBallIsInTheOffensiveZone) {
  Player p(2, Vec2(0.5, 0.0));
  const auto& out = p.step(role::floater, Vec2(1.5, 0.0));
  EXPECT_EQ(out.playing_as, role::forward);
  EXPECT_EQ(out.state, "acquire");
  EXPECT_NEAR(out.drive.speed, p.params.speeds.forward.acquire, 1e-9);
}

TEST(Floater, PlaysHalfbackWhenTheBallIsInTheDefensiveZone) {
  Player p(2, Vec2(-2.0, 0.0));
  const auto& out = p.step(role::floater, Vec2(-1.5, 0.0));
  EXPECT_EQ(out.playing_as, role::halfback);
  EXPECT_EQ(out.state, "acquire");
  EXPECT_EQ(p.controller.floater_sub_role(), SubRole::halfback);
}

TEST(Floater, DropsBackWhenTheHalfbackHasTheBallOutsideTheDefensiveZone) {
  Player p(2, Vec2(1.0, 1.5));
  const CoordinationMessage msgs[] = {position_of(1, Vec2(1.0, 0.0), role::halfback, 1),
                                      have_ball(1, role::halfback, true, 1)};
  const auto& out = p.step(role::floater, Vec2(1.3, 0.0), false, msgs);
  EXPECT_EQ(out.playing_as, role::halfback);
  EXPECT_NE(out.state, "acquire");
  EXPECT_FALSE(out.claims_ball);
  EXPECT_LT(p.controller.homebase().x(), 0.0);  // its homebase is in the defensive zone
  // ...the one farther from the halfback (on the halfback's left side... it is at y=0: either; check farthest).
  const Vec2 l = kField.halfback_home(Side::left), r = kField.halfback_home(Side::right);
  const Vec2 h(1.0, 0.0);
  EXPECT_GE((p.controller.homebase() - h).norm(), std::min((l - h).norm(), (r - h).norm()));
}

// ---- VI.B/VI.C claiming and offensive support through the controller ---------------------------------------------

TEST(OffensivePlay, ForwardSupportsTheFloaterWithTheBall) {
  Player p(3, Vec2(0.5, 2.0));
  const CoordinationMessage msgs[] = {position_of(2, Vec2(1.0, 0.5), role::floater, 1),
                                      have_ball(2, role::floater, true, 1)};
  const auto& out = p.step(role::forward, Vec2(1.3, 0.5), false, msgs);
  EXPECT_EQ(out.state, "support");
  EXPECT_FALSE(out.claims_ball);
  // It heads for just behind and to the left of the floater: (0, 1.5).
  for (int i = 0; i < 300; ++i) {
    const CoordinationMessage refresh[] = {position_of(2, Vec2(1.0, 0.5), role::floater, 2 + i),
                                           have_ball(2, role::floater, true, 2 + i)};
    p.drive(role::forward, Vec2(1.3, 0.5), false, refresh);
  }
  EXPECT_EQ(p.last.state, "support");
  EXPECT_LT((p.pose.position - Vec2(0.0, 1.5)).norm(), 0.5);
}

TEST(OffensivePlay, ForwardSupportsTheHalfbackWithTheBall) {
  Player p(3, Vec2(1.0, -1.5));
  const CoordinationMessage msgs[] = {position_of(1, Vec2(0.5, 0.0), role::halfback, 1),
                                      have_ball(1, role::halfback, true, 1)};
  EXPECT_EQ(p.step(role::forward, Vec2(0.8, 0.0), false, msgs).state, "support");
}

TEST(OffensivePlay, FloaterSupportsTheForwardWithTheBall) {
  Player p(2, Vec2(1.0, -1.5));
  const CoordinationMessage msgs[] = {position_of(3, Vec2(2.0, 0.0), role::forward, 1),
                                      have_ball(3, role::forward, true, 1)};
  const auto& out = p.step(role::floater, Vec2(2.3, 0.0), false, msgs);
  EXPECT_EQ(out.state, "support");
  EXPECT_EQ(out.playing_as, role::forward);
}

TEST(OffensivePlay, SupportEndsWhenTheHolderReleasesTheBall) {
  Player p(3, Vec2(0.5, 2.0));
  const CoordinationMessage claim[] = {position_of(2, Vec2(1.0, 0.5), role::floater, 1),
                                       have_ball(2, role::floater, true, 1)};
  EXPECT_EQ(p.step(role::forward, Vec2(1.3, 0.5), false, claim).state, "support");
  const CoordinationMessage release[] = {have_ball(2, role::floater, false, 2)};
  EXPECT_EQ(p.step(role::forward, Vec2(1.3, 0.5), false, release).state, "acquire");
}

TEST(OffensivePlay, APlayerClaimsTheBallWithinOneMetreAndSaysSo) {
  Player p(3, Vec2(1.0, 0.0));
  EXPECT_FALSE(p.step(role::forward, Vec2(2.5, 0.0)).claims_ball);  // acquiring, 1.5 m away
  const auto& out = p.step(role::forward, Vec2(1.8, 0.0));
  EXPECT_TRUE(out.claims_ball);
  bool said = false;
  for (const auto& m : out.messages)
    if (const auto* h = std::get_if<HaveBallMessage>(&m)) said = h->have_ball && h->role == role::forward && h->robot == 3;
  EXPECT_TRUE(said);
}

TEST(OffensivePlay, ALowerRankedPlayerGivesUpItsClaimWhenAHigherRankedOneClaims) {
  Player p(3, Vec2(1.0, 0.0));
  ASSERT_TRUE(p.step(role::forward, Vec2(1.5, 0.0)).claims_ball);
  const CoordinationMessage msgs[] = {position_of(2, Vec2(1.8, 0.6), role::floater, 1),
                                      have_ball(2, role::floater, true, 1)};
  const auto& out = p.step(role::forward, Vec2(1.5, 0.0), false, msgs);
  EXPECT_FALSE(out.claims_ball);
  EXPECT_EQ(out.state, "support");
  bool released = false;
  for (const auto& m : out.messages)
    if (const auto* h = std::get_if<HaveBallMessage>(&m)) released = !h->have_ball;
  EXPECT_TRUE(released);
}

TEST(OffensivePlay, APlayerThatDoesNotSupportTheHolderYieldsAndGoesHome) {
  // The goalie has the ball; the halfback (which supports nobody) stops acquiring.
  Player p(1, Vec2(-3.0, 1.0));
  EXPECT_EQ(p.step(role::halfback, Vec2(-3.3, 0.5)).state, "acquire");
  const CoordinationMessage msgs[] = {position_of(0, Vec2(-3.6, 0.5), role::goalie, 1),
                                      have_ball(0, role::goalie, true, 1)};
  const auto& out = p.step(role::halfback, Vec2(-3.3, 0.5), false, msgs);
  EXPECT_EQ(out.state, "return_home");
  EXPECT_FALSE(out.claims_ball);
}

TEST(OffensivePlay, AHigherRankedPlayerKeepsAcquiringDespiteALowerRankedClaim) {
  Player p(1, Vec2(-1.0, 0.0));
  const CoordinationMessage msgs[] = {position_of(3, Vec2(-0.3, 0.5), role::forward, 1),
                                      have_ball(3, role::forward, true, 1)};
  const auto& out = p.step(role::halfback, Vec2(-0.5, 0.0), false, msgs);
  EXPECT_EQ(out.state, "acquire");
  EXPECT_TRUE(out.claims_ball);
}
