// Goalie support by the halfback (paper VI.C, Fig. 4): the machine alone, state by state.
#include <gtest/gtest.h>

#include "roleswap/behaviours/coordination.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;

namespace {
struct GoalieSupportTest : ::testing::Test {
  Field field{FieldParams{}};
  GoalieSupportParams params{};
  GoalieSupport support{field, params};
  GoalieMessage leaving(Side s) { return {100, 0, GoalieAction::leaving, s}; }
  GoalieMessage entering(Side s) { return {200, 0, GoalieAction::entering, s}; }
};
}  // namespace

TEST_F(GoalieSupportTest, InactiveUntilTheGoalieLeaves) {
  EXPECT_EQ(support.state(), SupportState::inactive);
  support.update(Vec2(-2.0, 1.0), Vec2(-4.0, 0.0), 0);
  EXPECT_EQ(support.state(), SupportState::inactive);
}

TEST_F(GoalieSupportTest, GoalieLeavingRightSendsTheHalfbackInFromTheLeft) {
  support.on_goalie_message(leaving(Side::right), Vec2(-2.0, -1.0), 0);
  EXPECT_EQ(support.state(), SupportState::to_entry);
  EXPECT_EQ(support.entry_side(), Side::left);
  EXPECT_GT(support.entry_point().y(), 0.0);
  EXPECT_TRUE(field.penalty_box().contains(support.entry_point()));  // into the goal mouth
}

TEST_F(GoalieSupportTest, GoalieLeavingLeftSendsTheHalfbackInFromTheRight) {
  support.on_goalie_message(leaving(Side::left), Vec2(-2.0, 1.0), 0);
  EXPECT_EQ(support.entry_side(), Side::right);
  EXPECT_LT(support.entry_point().y(), 0.0);
}

TEST_F(GoalieSupportTest, ACentreExitSendsTheHalfbackInOnItsOwnSide) {
  support.on_goalie_message(leaving(Side::centre), Vec2(-2.0, -1.0), 0);
  EXPECT_EQ(support.entry_side(), Side::right);
}

TEST_F(GoalieSupportTest, EntryThenCrossingThenGuardingJustInFrontOfTheBox) {
  support.on_goalie_message(leaving(Side::right), Vec2(-2.0, 1.0), 0);
  support.update(Vec2(-3.0, 1.0), std::nullopt, 1);
  EXPECT_EQ(support.state(), SupportState::to_entry);
  support.update(support.entry_point(), std::nullopt, 2);
  EXPECT_EQ(support.state(), SupportState::crossing);
  EXPECT_EQ(support.target(), support.guard_point());
  const Rect box = field.penalty_box();
  EXPECT_FALSE(box.contains(support.guard_point()));
  EXPECT_LT(support.guard_point().x() - box.max_x, 0.5);  // just in front
  support.update(support.guard_point(), std::nullopt, 3);
  EXPECT_EQ(support.state(), SupportState::guarding);
}

TEST_F(GoalieSupportTest, InterceptsWhenTheBallEntersTheGoaliesZoneAndGuardsAgainAfter) {
  support.on_goalie_message(leaving(Side::right), Vec2(-2.0, 1.0), 0);
  support.update(support.entry_point(), std::nullopt, 1);
  support.update(support.guard_point(), std::nullopt, 2);
  support.update(support.guard_point(), Vec2(0.0, 0.0), 3);  // ball far away: keep guarding
  EXPECT_EQ(support.state(), SupportState::guarding);
  support.update(support.guard_point(), Vec2(-3.5, 0.5), 4);
  EXPECT_EQ(support.state(), SupportState::intercepting);
  support.update(Vec2(-3.2, 0.5), Vec2(-2.0, 0.5), 5);  // cleared
  EXPECT_EQ(support.state(), SupportState::guarding);
}

TEST_F(GoalieSupportTest, GoalieEnteringEndsSupportFromAnyState) {
  for (int target = 0; target < 3; ++target) {
    GoalieSupport s(field, params);
    s.on_goalie_message(leaving(Side::right), Vec2(-2.0, 1.0), 0);
    if (target >= 1) s.update(s.entry_point(), std::nullopt, 1);
    if (target >= 2) s.update(s.guard_point(), std::nullopt, 2);
    s.on_goalie_message(entering(Side::centre), Vec2(-3.0, 0.0), 3);
    EXPECT_EQ(s.state(), SupportState::inactive);
  }
}

TEST_F(GoalieSupportTest, ARepeatedLeavingMessageDoesNotRestartSupport) {
  support.on_goalie_message(leaving(Side::right), Vec2(-2.0, 1.0), 0);
  support.update(support.entry_point(), std::nullopt, 1);
  support.on_goalie_message(leaving(Side::left), Vec2(-4.0, 0.9), 2);
  EXPECT_EQ(support.state(), SupportState::crossing);
  EXPECT_EQ(support.entry_side(), Side::left);
}

TEST_F(GoalieSupportTest, TheHalfbackLeavesTheBoxBeforeTheTenSecondRule) {
  support.on_goalie_message(leaving(Side::right), Vec2(-2.0, 1.0), 0);
  support.update(support.entry_point(), std::nullopt, 1'000'000);  // in the box from here
  EXPECT_EQ(support.state(), SupportState::crossing);
  support.update(Vec2(-4.0, 0.5), std::nullopt, 1'000'000 + params.box_time_budget_us - 1);
  EXPECT_EQ(support.state(), SupportState::crossing);
  support.update(Vec2(-4.0, 0.5), std::nullopt, 1'000'000 + params.box_time_budget_us);
  EXPECT_EQ(support.state(), SupportState::guarding);  // heads out to the guard point
  EXPECT_LT(params.box_time_budget_us, params.box_time_limit_us);
  EXPECT_EQ(params.box_time_limit_us, 10'000'000);
  // And it does not go back into the box to intercept while over the budget.
  support.update(Vec2(-4.0, 0.5), Vec2(-4.0, 0.0), 1'000'000 + params.box_time_budget_us + 1);
  EXPECT_EQ(support.state(), SupportState::guarding);
}
