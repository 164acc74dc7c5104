#include "roleswap/sim/monitor.hpp"

#include <algorithm>
#include <stdexcept>

namespace roleswap::sim {

const char* to_string(BreachKind k) {
  switch (k) {
    case BreachKind::double_role: return "double-role";
    case BreachKind::claim_hierarchy: return "claim-hierarchy";
    case BreachKind::lock_held: return "lock-held";
  }
  return "?";
}

std::string Breach::describe() const {
  const std::string t = std::to_string(static_cast<double>(at) * 1e-6) + " s";
  switch (kind) {
    case BreachKind::double_role:
      return "role " + std::to_string(role) + " held by robots " + std::to_string(robot) + " and " +
             std::to_string(other) + " at " + t;
    case BreachKind::claim_hierarchy:
      return "robot " + std::to_string(robot) + " claims the ball though it knows robot " + std::to_string(other) +
             " outranks its claim, at " + t;
    case BreachKind::lock_held:
      return "robot " + std::to_string(robot) + " stayed in one attempt past the bound, at " + t;
  }
  return "?";
}

double MonitorReport::roleless_total() const {
  double s = 0;
  for (double v : roleless_seconds) s += v;
  return s;
}

InvariantMonitor::InvariantMonitor(int team_size, MonitorOptions options) : n_(team_size), options_(options) {
  if (team_size < 1 || team_size > static_cast<int>(kMaxRobots)) throw std::invalid_argument("monitor: bad team size");
}

void InvariantMonitor::record(const Breach& b) {
  if (!any_breach_) first_breach_at_ = b.at;
  any_breach_ = true;
  if (report_.breaches.size() < MonitorReport::kMaxKept) report_.breaches.push_back(b);
}

void InvariantMonitor::check(TimeUs now, std::span<const RobotSample> robots) {
  if (!options_.enabled) return;
  const int n = std::min<int>(n_, static_cast<int>(robots.size()));
  if (started_ && now > last_) {
    const double dt = static_cast<double>(now - last_) * 1e-6;
    if (last_double_) report_.double_role_seconds += dt;
    if (last_overlap_) report_.claim_overlap_seconds += dt;
    for (int r = 0; r < n; ++r)
      if (last_roleless_[static_cast<std::size_t>(r)]) report_.roleless_seconds[static_cast<std::size_t>(r)] += dt;
  }
  started_ = true;
  last_ = std::max(last_, now);
  ++report_.checks;

  // Exclusive roles.
  bool dbl = false;
  Breach first{};
  std::array<RobotId, 256> holder;
  holder.fill(kNoRobot);
  for (int r = 0; r < n; ++r) {
    const RoleId role = robots[static_cast<std::size_t>(r)].role;
    if (role == kNoRole) continue;
    if (holder[role] != kNoRobot) {
      if (!dbl) first = {BreachKind::double_role, now, holder[role], static_cast<RobotId>(r), role};
      dbl = true;
    } else {
      holder[role] = static_cast<RobotId>(r);
    }
  }
  if (dbl && !last_double_) {
    ++report_.double_role_moments;
    record(first);
  }
  last_double_ = dbl;

  // Ball claims.
  int claimers = 0;
  for (int r = 0; r < n; ++r) {
    const RobotSample& s = robots[static_cast<std::size_t>(r)];
    if (!s.claims_ball) continue;
    ++claimers;
    if (s.outranking_claim != kNoRobot) {
      ++report_.claim_breaches;
      record({BreachKind::claim_hierarchy, now, static_cast<RobotId>(r), s.outranking_claim, s.role});
    }
  }
  const bool overlap = claimers >= 2;
  if (overlap && !last_overlap_) ++report_.claim_overlap_moments;
  last_overlap_ = overlap;

  // Locks released, and role-less time.
  for (int r = 0; r < n; ++r) {
    const auto i = static_cast<std::size_t>(r);
    const RobotSample& s = robots[i];
    last_roleless_[i] = s.role == kNoRole;
    const bool busy = s.phase != Phase::idle && s.phase != Phase::backoff;
    if (busy && (!in_attempt_[i] || !(attempt_[i] == s.attempt))) {
      attempt_since_[i] = now;
      attempt_[i] = s.attempt;
      lock_flagged_[i] = false;
    }
    in_attempt_[i] = busy;
    if (!busy) continue;
    const TimeUs held = now - attempt_since_[i];
    report_.longest_attempt_seconds = std::max(report_.longest_attempt_seconds, static_cast<double>(held) * 1e-6);
    if (held > options_.lock_bound_us && !lock_flagged_[i]) {
      lock_flagged_[i] = true;
      ++report_.lock_breaches;
      record({BreachKind::lock_held, now, static_cast<RobotId>(r), kNoRobot, s.role});
    }
  }
}

}  // namespace roleswap::sim
