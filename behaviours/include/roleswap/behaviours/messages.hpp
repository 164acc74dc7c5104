// The collaboration and coordination messages of Fig. 3, as plain values, and the outbox type.
#pragma once

#include <cstddef>
#include <variant>

#include "roleswap/behaviours/geometry.hpp"
#include "roleswap/fixed_vector.hpp"
#include "roleswap/types.hpp"

namespace roleswap::behaviours {

/// "position": sent by every player to say where it is (paper V.A).
struct PositionMessage {
  TimeUs time = 0;
  RobotId robot = 0;
  Vec2 position = Vec2::Zero();  ///< world frame, m (Fig. 3 also gives it in polar form: polar())
  double heading = 0.0;          ///< world frame, rad
  /// Extension to Fig. 3: the sender's current role. With dynamic role assignment roles move, and
  /// hierarchical avoidance and the policies need to know who plays what. kNoRole if it holds none.
  RoleId role = kNoRole;
};

/// "have-ball": sent while a player acquires the ball within 1 m of it (haveball = true), and once
/// when it stops claiming it (haveball = false) (paper V.A, VI.B).
struct HaveBallMessage {
  TimeUs time = 0;
  RobotId robot = 0;
  bool have_ball = false;
  RoleId role = kNoRole;
};

enum class GoalieAction : std::uint8_t { leaving = 0, entering = 1 };

inline constexpr std::string_view to_string(GoalieAction a) {
  return a == GoalieAction::leaving ? "leaving" : "entering";
}

/// "goalie": sent by the goalie when it leaves or enters the penalty box, with the side (paper VI.C).
struct GoalieMessage {
  TimeUs time = 0;
  RobotId robot = 0;
  GoalieAction behaviour = GoalieAction::leaving;
  Side side = Side::centre;
};

using CoordinationMessage = std::variant<PositionMessage, HaveBallMessage, GoalieMessage>;

inline RobotId sender(const CoordinationMessage& m) {
  return std::visit([](const auto& x) { return x.robot; }, m);
}
inline TimeUs sent_at(const CoordinationMessage& m) {
  return std::visit([](const auto& x) { return x.time; }, m);
}

/// At most one message of each kind per step, plus a have-ball release: 4 is always enough.
inline constexpr std::size_t kMaxOutgoing = 4;
using Outbox = FixedVector<CoordinationMessage, kMaxOutgoing>;

/// The polar form of a world point (range from the field centre, angle), as Fig. 3 also gives it.
inline Vec2 polar(const Vec2& p) { return {p.norm(), std::atan2(p.y(), p.x())}; }

}  // namespace roleswap::behaviours
