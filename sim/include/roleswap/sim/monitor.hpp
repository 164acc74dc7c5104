// The invariant monitor: checked at every control tick of a team that runs the role-swap protocol,
// from the true state of every robot's protocol node and controller (a global view no robot has).
//   exclusive roles  no role is held by two robots of the team (the protocol's safety property);
//   ball claims      no robot claims the ball while it knows of a current claim by a teammate that
//                    outranks it (the hierarchy of paper VI.B);
//   locks released   no robot stays in a protocol attempt (locked, released or initiating) longer
//                    than a bound;
// and it measures the time each robot spends without a role and the time two robots claim the ball
// at once (which message delay makes legitimate, so it is measured, not a breach).
// With stop_on_breach, the first breach asks the host to stop the run (the host records the tick,
// the seed and a replay file).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "roleswap/node.hpp"
#include "roleswap/types.hpp"

namespace roleswap::sim {

struct MonitorOptions {
  bool enabled = true;
  bool stop_on_breach = true;
  /// Longest a robot may stay in one attempt (any non-idle, non-backoff phase) before it is a breach.
  TimeUs lock_bound_us = 20'000'000;
};

enum class BreachKind : std::uint8_t { double_role = 0, claim_hierarchy = 1, lock_held = 2 };
const char* to_string(BreachKind k);

struct Breach {
  BreachKind kind = BreachKind::double_role;
  TimeUs at = 0;
  RobotId robot = kNoRobot;
  RobotId other = kNoRobot;
  RoleId role = kNoRole;
  std::string describe() const;
};

/// What the monitor sees of one robot at one check.
struct RobotSample {
  RoleId role = kNoRole;           ///< Node::role()
  Phase phase = Phase::idle;       ///< Node::phase()
  Attempt attempt{};               ///< Node::attempt(): a new attempt restarts the lock clock
  bool claims_ball = false;        ///< the controller claims the ball this tick
  RobotId outranking_claim = kNoRobot;  ///< a teammate whose current claim outranks this robot's, as it knows
};

struct MonitorReport {
  std::uint64_t checks = 0;
  std::uint64_t double_role_moments = 0;  ///< times the team went from exclusive roles to a role held twice
  double double_role_seconds = 0;         ///< time with some role held twice
  std::uint64_t claim_breaches = 0;
  std::uint64_t lock_breaches = 0;
  std::uint64_t claim_overlap_moments = 0;
  double claim_overlap_seconds = 0;       ///< time two or more robots claim the ball at once
  std::array<double, kMaxRobots> roleless_seconds{};
  double longest_attempt_seconds = 0;     ///< longest stay of a robot in one attempt
  std::vector<Breach> breaches;           ///< the first kMaxKept breaches
  static constexpr std::size_t kMaxKept = 16;

  std::uint64_t total_breaches() const { return double_role_moments + claim_breaches + lock_breaches; }
  double roleless_total() const;
};

class InvariantMonitor {
 public:
  explicit InvariantMonitor(int team_size, MonitorOptions options = {});
  /// One check at `now` (non-decreasing). Time since the previous check is charged to the state
  /// seen then (sample and hold at the control ticks).
  void check(TimeUs now, std::span<const RobotSample> robots);

  const MonitorReport& report() const { return report_; }
  const MonitorOptions& options() const { return options_; }
  bool breached() const { return report_.total_breaches() > 0; }
  bool stop_requested() const { return options_.stop_on_breach && breached(); }
  /// The time of the first breach (valid when breached()).
  TimeUs first_breach_at() const { return first_breach_at_; }

 private:
  void record(const Breach& b);

  int n_;
  MonitorOptions options_;
  MonitorReport report_;
  bool started_ = false;
  TimeUs last_ = 0;
  bool last_double_ = false;
  bool last_overlap_ = false;
  std::array<bool, kMaxRobots> last_roleless_{};
  std::array<bool, kMaxRobots> in_attempt_{};
  std::array<bool, kMaxRobots> lock_flagged_{};
  std::array<TimeUs, kMaxRobots> attempt_since_{};
  std::array<Attempt, kMaxRobots> attempt_{};
  TimeUs first_breach_at_ = 0;
  bool any_breach_ = false;
};

}  // namespace roleswap::sim
