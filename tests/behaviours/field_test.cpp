// Field geometry and parameters (paper V.B penalty spots; Fig. 2 zones).
#include <gtest/gtest.h>

#include "roleswap/behaviours/field.hpp"
#include "roleswap/behaviours/roles.hpp"

using namespace roleswap::behaviours;

TEST(Field, NinePenaltySpotsOnTheCentreLineAndTwoMetresInFrontOfEachGoal) {
  const Field f{FieldParams{}};
  const auto spots = f.penalty_spots();
  int centre_line = 0, ours = 0, theirs = 0;
  for (const Vec2& s : spots) {
    if (s.x() == 0.0) ++centre_line;
    if (std::fabs(s.x() - (-4.5 + 2.0)) < 1e-12) ++ours;
    if (std::fabs(s.x() - (4.5 - 2.0)) < 1e-12) ++theirs;
  }
  EXPECT_EQ(centre_line, 3);
  EXPECT_EQ(ours, 3);
  EXPECT_EQ(theirs, 3);
}

TEST(Field, DangerZonesExtendPastTheFieldLines) {  // Fig. 2
  const Field f{FieldParams{}};
  EXPECT_LT(f.goalie_zone().min_x, -f.half_length());
  EXPECT_LT(f.halfback_zone().min_x, -f.half_length());
  EXPECT_GT(f.halfback_zone().max_y, f.half_width());
  EXPECT_GT(f.forward_zone().max_x, f.half_length());
  EXPECT_TRUE(f.forward_zone().contains(Vec2(4.7, 2.7)));  // just outside the field, still the forward's
}

TEST(Field, ForwardZoneIsTheOpponentsHalfAndTheHalfbackZoneOurs) {  // paper IV
  const Field f{FieldParams{}};
  EXPECT_TRUE(f.forward_zone().contains(Vec2(0.5, 0.0)));
  EXPECT_FALSE(f.forward_zone().contains(Vec2(-0.5, 0.0)));
  EXPECT_TRUE(f.halfback_zone().contains(Vec2(-0.5, 0.0)));
  EXPECT_FALSE(f.halfback_zone().contains(Vec2(0.5, 0.0)));
}

TEST(Field, GoalieHomeIsJustInFrontOfTheCentreOfOurGoal) {  // paper IV
  const Field f{FieldParams{}};
  EXPECT_EQ(f.goalie_home().y(), 0.0);
  EXPECT_GT(f.goalie_home().x(), -f.half_length());
  EXPECT_TRUE(f.penalty_box().contains(f.goalie_home()));
}

TEST(Field, UpperOffensiveZoneIsTheQuarterNearestTheirGoal) {  // paper VII.B
  const Field f{FieldParams{}};
  EXPECT_TRUE(f.in_upper_offensive_zone(Vec2(3.0, 1.0)));
  EXPECT_FALSE(f.in_upper_offensive_zone(Vec2(1.5, 0.0)));
}

TEST(Params, DefaultsAreValidAndBadValuesAreNamed) {
  BehaviourParams p;
  EXPECT_EQ(check_params(p), nullptr);
  p.team_size = 3;
  EXPECT_NE(check_params(p), nullptr);
  p = BehaviourParams{};
  p.drive.top_speed = std::nan("");
  EXPECT_NE(check_params(p), nullptr);
  p = BehaviourParams{};
  p.goalie_support.box_time_budget_us = 11'000'000;  // over the 10 s rule
  EXPECT_NE(check_params(p), nullptr);
}

TEST(Roles, IdsNamesAndHierarchy) {
  EXPECT_EQ(role::goalie, 0);
  EXPECT_EQ(role::halfback, 1);
  EXPECT_EQ(role::floater, 2);
  EXPECT_EQ(role::forward, 3);
  EXPECT_EQ(role_name(role::floater), "floater");
  EXPECT_EQ(role_name(roleswap::kNoRole), "none");
  EXPECT_TRUE(outranks(role::goalie, role::halfback));
  EXPECT_TRUE(outranks(role::halfback, role::floater));
  EXPECT_TRUE(outranks(role::floater, role::forward));
  EXPECT_FALSE(outranks(role::forward, role::floater));
  EXPECT_TRUE(outranks(role::forward, roleswap::kNoRole));
  const auto cfg = soccer_team_config();
  EXPECT_EQ(roleswap::check_config(cfg), nullptr);
  EXPECT_EQ(cfg.pinned_robot[role::goalie], 0);
}
