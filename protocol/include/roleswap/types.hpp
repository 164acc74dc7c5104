// Basic vocabulary of roleswap: robots, roles, assignments, time. Standard library only, C++17.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace roleswap {

/// Index of a robot inside its team, 0 .. robots-1.
using RobotId = std::uint8_t;
/// Index of a role inside the team's role set, 0 .. roles-1, or kNoRole.
using RoleId = std::uint8_t;
/// Time as told by the host, in microseconds on any monotonic clock. The core never reads a clock.
using TimeUs = std::int64_t;

inline constexpr std::size_t kMaxRobots = 16;
inline constexpr std::size_t kMinRobots = 2;
inline constexpr RoleId kNoRole = 0xFF;
inline constexpr RobotId kNoRobot = 0xFF;
inline constexpr TimeUs kNever = INT64_MAX;

/// A role per robot (kNoRole where a robot holds none). Entries past the team size are kNoRole.
struct Assignment {
  std::array<RoleId, kMaxRobots> role_of{};

  constexpr Assignment() {
    for (auto& r : role_of) r = kNoRole;
  }
  constexpr RoleId& operator[](std::size_t robot) { return role_of[robot]; }
  constexpr const RoleId& operator[](std::size_t robot) const { return role_of[robot]; }
  friend constexpr bool operator==(const Assignment& a, const Assignment& b) {
    for (std::size_t i = 0; i < kMaxRobots; ++i)
      if (a.role_of[i] != b.role_of[i]) return false;
    return true;
  }
  friend constexpr bool operator!=(const Assignment& a, const Assignment& b) { return !(a == b); }
};

}  // namespace roleswap
