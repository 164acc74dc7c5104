// The small state-machine type (paper III: Clay FSMs whose states activate assemblages).
#include <gtest/gtest.h>

#include "roleswap/behaviours/fsm.hpp"

using namespace roleswap::behaviours;

enum class S { a, b, c };

TEST(StateMachine, TracksStateEntryTimeAndTransitions) {
  StateMachine<S> m(S::a, 100);
  EXPECT_TRUE(m.in(S::a));
  EXPECT_EQ(m.time_in_state(350), 250);
  EXPECT_FALSE(m.transition(S::a, 400));  // staying put keeps the timer
  EXPECT_EQ(m.entered_at(), 100);
  EXPECT_TRUE(m.transition(S::b, 500));
  EXPECT_EQ(m.state(), S::b);
  EXPECT_EQ(m.previous(), S::a);
  EXPECT_EQ(m.entered_at(), 500);
  EXPECT_EQ(m.transitions(), 1u);
  m.reset(S::b, 900);  // a reset restarts the timer even in the same state
  EXPECT_EQ(m.entered_at(), 900);
  EXPECT_EQ(m.transitions(), 2u);
}
