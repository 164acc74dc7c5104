// A small finite-state machine: the current state, when it was entered, and how often it changed.
// Each role's behaviour is such a machine whose states activate assemblages (Clay's style).
#pragma once

#include <cstdint>

#include "roleswap/types.hpp"

namespace roleswap::behaviours {

template <class State>
class StateMachine {
 public:
  explicit StateMachine(State initial, TimeUs now = 0) : state_(initial), previous_(initial), entered_(now) {}

  State state() const { return state_; }
  State previous() const { return previous_; }
  TimeUs entered_at() const { return entered_; }
  TimeUs time_in_state(TimeUs now) const { return now - entered_; }
  std::uint32_t transitions() const { return transitions_; }
  bool in(State s) const { return state_ == s; }

  /// Moves to `next`; staying in the same state changes nothing (the timer keeps running).
  /// Returns true when the state changed.
  bool transition(State next, TimeUs now) {
    if (next == state_) return false;
    previous_ = state_;
    state_ = next;
    entered_ = now;
    ++transitions_;
    return true;
  }
  /// Starts over in `s` (used when the robot's role changes).
  void reset(State s, TimeUs now) {
    previous_ = state_;
    state_ = s;
    entered_ = now;
    ++transitions_;
  }

 private:
  State state_;
  State previous_;
  TimeUs entered_;
  std::uint32_t transitions_ = 0;
};

}  // namespace roleswap::behaviours
