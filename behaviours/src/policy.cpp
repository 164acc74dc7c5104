#include "roleswap/behaviours/policy.hpp"

#include <algorithm>
#include <cmath>

#include "roleswap/behaviours/hungarian.hpp"

namespace roleswap::behaviours {

RobotId TeamView::holder(RoleId role) const {
  for (RobotId r = 0; r < team_size; ++r)
    if (roles[r] == role) return r;
  return kNoRobot;
}

bool TeamView::complete() const {
  for (RoleId role = 0; role < kSoccerRoles; ++role) {
    int count = 0;
    for (RobotId r = 0; r < team_size; ++r)
      if (roles[r] == role) {
        if (!known[r]) return false;
        ++count;
      }
    if (count != 1) return false;
  }
  return true;
}

TeamView make_team_view(const WorldModel& w, RoleId self_role) {
  TeamView t;
  t.team_size = w.team_size();
  t.self = w.self();
  for (RobotId r = 0; r < t.team_size; ++r) {
    if (r == t.self) {
      t.known[r] = true;
      t.position[r] = w.pose().position;
      t.roles[r] = self_role;
    } else if (w.fresh(r)) {
      t.known[r] = true;
      t.position[r] = w.teammate(r).position;
      t.roles[r] = w.teammate(r).role;
    } else {
      t.position[r] = Vec2::Zero();
    }
  }
  t.ball_known = w.ball_known();
  t.ball = w.ball();
  return t;
}

bool valid_proposal(const Assignment& proposal, const Assignment& current, std::uint8_t team_size) {
  if (team_size > kMaxRobots) return false;
  std::array<int, kSoccerRoles> count{};
  RobotId goalie_now = kNoRobot, goalie_then = kNoRobot;
  for (std::size_t r = 0; r < kMaxRobots; ++r) {
    const RoleId role = proposal[r];
    if (r >= team_size) {
      if (role != kNoRole) return false;
      continue;
    }
    if (role == kNoRole) continue;
    if (!is_soccer_role(role)) return false;
    ++count[role];
    if (role == role::goalie) goalie_now = static_cast<RobotId>(r);
    if (current[r] == role::goalie) goalie_then = static_cast<RobotId>(r);
  }
  for (int c : count)
    if (c != 1) return false;
  if (goalie_then != kNoRobot && goalie_then != goalie_now) return false;
  return proposal != current;
}

// ---- case-based ----------------------------------------------------------------------------------

std::optional<Assignment> paper_rotation(const Assignment& current) {
  RobotId h = kNoRobot, f = kNoRobot, fl = kNoRobot;
  for (RobotId r = 0; r < kMaxRobots; ++r) {
    if (current[r] == role::halfback) h = r;
    if (current[r] == role::forward) f = r;
    if (current[r] == role::floater) fl = r;
  }
  if (h == kNoRobot || f == kNoRobot || fl == kNoRobot) return std::nullopt;
  Assignment next = current;
  next[h] = role::forward;
  next[f] = role::floater;
  next[fl] = role::halfback;
  return next;
}

bool case_based_trigger(const PolicyInput& in, const Field& f, double from) {
  if (in.self_role != role::halfback || !in.lost_tight_control) return false;
  const TeamView& t = in.team;
  if (t.self >= t.team_size || t.position[t.self].x() < from * f.half_length()) return false;
  return !t.ball_known || f.in_offensive_zone(t.ball);
}

std::optional<Assignment> CaseBasedPolicy::propose(const PolicyInput& in) {
  if (!case_based_trigger(in, field_, from_) || !in.team.complete()) return std::nullopt;
  auto next = paper_rotation(in.team.roles);
  if (!next || !valid_proposal(*next, in.team.roles, in.team.team_size)) return std::nullopt;
  return next;
}

// ---- shared ------------------------------------------------------------------------------------------

std::array<Vec2, kSoccerRoles> role_positions(const TeamView& t, const Field& f, const SchemaParams& s) {
  std::array<Vec2, kSoccerRoles> pos;
  const Vec2 ball = t.ball;
  Rect inside = f.bounds();
  inside.min_x += 0.3;
  inside.max_x -= 0.3;
  inside.min_y += 0.3;
  inside.max_y -= 0.3;
  pos[role::goalie] = f.goalie_home();
  Vec2 to_goal = f.their_goal() - ball;
  to_goal = to_goal.norm() > 1e-9 ? Vec2(to_goal.normalized()) : Vec2(1.0, 0.0);
  pos[role::forward] = inside.clamp(ball - s.ball_behind_distance * to_goal);
  pos[role::floater] = inside.clamp(ball + Vec2(-1.5, 0.0));
  pos[role::halfback] = Vec2(std::min(-1.0, (f.our_goal().x() + ball.x()) / 2), ball.y() / 2);
  return pos;
}

bool is_designated_initiator(const Assignment& proposal, const Assignment& current, RobotId self) {
  for (RobotId r = 0; r < kMaxRobots; ++r)
    if (proposal[r] != current[r]) return r == self;
  return false;
}

// ---- utility -------------------------------------------------------------------------------------

double role_utility(RoleId role, const Vec2& p, const TeamView& t, const Field& f, const SchemaParams& s) {
  const auto pos = role_positions(t, f, s);
  if (role == role::forward) {
    // Close to the ball, and not on the goal side of it (it would have to go round).
    return -(p - t.ball).norm() - 0.5 * std::max(0.0, p.x() - t.ball.x());
  }
  if (is_soccer_role(role)) return -(p - pos[role]).norm();
  return -1e9;
}

Assignment UtilityPolicy::best(const TeamView& t) const {
  Assignment next;
  const RobotId goalie = t.holder(role::goalie);
  if (goalie != kNoRobot) next[goalie] = role::goalie;
  static constexpr RoleId kPriority[] = {role::forward, role::floater, role::halfback};
  for (RoleId role : kPriority) {
    RobotId chosen = kNoRobot;
    double best_utility = 0.0;
    for (RobotId r = 0; r < t.team_size; ++r) {
      if (!t.known[r] || r == goalie || next[r] != kNoRole) continue;
      const double u = role_utility(role, t.position[r], t, field_, s_) + (t.roles[r] == role ? p_.utility_hysteresis : 0.0);
      if (chosen == kNoRobot || u > best_utility) {
        chosen = r;
        best_utility = u;
      }
    }
    if (chosen != kNoRobot) next[chosen] = role;
  }
  return next;
}

std::optional<Assignment> UtilityPolicy::propose(const PolicyInput& in) {
  const TeamView& t = in.team;
  if (!t.complete() || !t.ball_known) {
    candidate_valid_ = false;
    return std::nullopt;
  }
  const Assignment b = best(t);
  if (b == t.roles || !valid_proposal(b, t.roles, t.team_size)) {
    candidate_valid_ = false;
    return std::nullopt;
  }
  if (!candidate_valid_ || b != candidate_) {
    candidate_valid_ = true;
    candidate_ = b;
    candidate_since_ = in.now;
  }
  if (in.now - candidate_since_ < p_.utility_dwell_us) return std::nullopt;
  if (!is_designated_initiator(b, t.roles, t.self)) return std::nullopt;
  return b;
}

// ---- cost --------------------------------------------------------------------------------------------

std::optional<CostPolicy::Evaluation> CostPolicy::evaluate(const TeamView& t) const {
  if (!t.complete() || !t.ball_known) return std::nullopt;
  const auto pos = role_positions(t, field_, s_);
  const RobotId goalie = t.holder(role::goalie);
  static constexpr RoleId kFieldRoles[] = {role::halfback, role::floater, role::forward};
  constexpr std::size_t rows = 3;
  std::array<RobotId, kMaxRobots> robot_of_col{};
  std::size_t cols = 0;
  for (RobotId r = 0; r < t.team_size; ++r)
    if (t.known[r] && r != goalie) robot_of_col[cols++] = r;
  if (cols < rows) return std::nullopt;
  std::array<double, kMaxAssignmentSize * kMaxAssignmentSize> cost{};
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j)
      cost[i * cols + j] = (t.position[robot_of_col[j]] - pos[kFieldRoles[i]]).norm();
  AssignmentSolution sol;
  if (!min_cost_assignment(std::span<const double>(cost.data(), rows * cols), rows, cols, sol)) return std::nullopt;
  Evaluation e;
  e.optimal_cost = sol.cost;
  if (goalie != kNoRobot) e.optimal[goalie] = role::goalie;
  for (std::size_t i = 0; i < rows; ++i) {
    e.optimal[robot_of_col[sol.column_of_row[i]]] = kFieldRoles[i];
    const RobotId holder = t.holder(kFieldRoles[i]);
    e.current_cost += (t.position[holder] - pos[kFieldRoles[i]]).norm();
  }
  return e;
}

std::optional<Assignment> CostPolicy::propose(const PolicyInput& in) {
  const auto e = evaluate(in.team);
  if (!e || !(e->optimal_cost < e->current_cost - p_.cost_margin)) return std::nullopt;
  if (!valid_proposal(e->optimal, in.team.roles, in.team.team_size)) return std::nullopt;
  if (!is_designated_initiator(e->optimal, in.team.roles, in.team.self)) return std::nullopt;
  return e->optimal;
}

std::unique_ptr<SwapPolicy> make_policy(const BehaviourParams& p) {
  switch (p.policy.kind) {
    case PolicyKind::none: return nullptr;
    case PolicyKind::case_based: return std::make_unique<CaseBasedPolicy>(p.field, p.policy.case_trigger_from);
    case PolicyKind::utility: return std::make_unique<UtilityPolicy>(p.field, p.schema, p.policy);
    case PolicyKind::cost: return std::make_unique<CostPolicy>(p.field, p.schema, p.policy);
  }
  return nullptr;
}

}  // namespace roleswap::behaviours
