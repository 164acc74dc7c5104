#include <cmath>

#include "roleswap/behaviours/params.hpp"
#include "roleswap/behaviours/roles.hpp"

namespace roleswap::behaviours {

namespace {
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool non_negative(double v) { return std::isfinite(v) && v >= 0.0; }
bool speeds_ok(const RoleSpeeds& s, double top) {
  return positive(s.travel) && positive(s.acquire) && positive(s.dribble) && s.travel <= top &&
         s.acquire <= top && s.dribble <= top;
}
}  // namespace

const char* check_params(const BehaviourParams& p) {
  if (p.team_size < kSoccerRoles || p.team_size > kMaxRobots) return "team_size must be between 4 and 16";
  const FieldParams& f = p.field;
  if (!positive(f.length) || !positive(f.width)) return "field length and width must be positive";
  if (!positive(f.goal_width) || f.goal_width >= f.width) return "goal_width must be positive and below the width";
  if (!positive(f.penalty_box_depth) || f.penalty_box_depth >= f.length / 2) return "bad penalty box depth";
  if (!positive(f.penalty_box_width) || f.penalty_box_width > f.width) return "bad penalty box width";
  if (!positive(f.penalty_spot_distance) || f.penalty_spot_distance >= f.length / 2) return "bad penalty spot distance";
  if (!non_negative(f.penalty_spot_lateral) || f.penalty_spot_lateral >= f.width / 2) return "bad penalty spot lateral offset";
  if (!non_negative(f.zone_margin)) return "zone_margin must be >= 0";
  if (!positive(f.goalie_zone_depth) || f.goalie_zone_depth >= f.length / 2) return "bad goalie zone depth";
  if (!positive(f.goalie_zone_half_width)) return "bad goalie zone half width";
  if (!positive(f.goalie_home_offset) || f.goalie_home_offset >= f.penalty_box_depth) return "goalie home must lie in the penalty box";
  if (!non_negative(f.halfback_home_lateral) || f.halfback_home_lateral >= f.width / 2) return "bad halfback home lateral offset";
  if (!non_negative(f.centre_half_width)) return "bad centre half width";
  const DriveParams& d = p.drive;
  if (!positive(d.wheel_base) || !positive(d.top_speed) || !positive(d.turn_gain) || !positive(d.max_turn_rate) ||
      !positive(d.search_turn_rate) || !positive(d.turn_in_place_angle))
    return "drive parameters must be positive";
  if (!speeds_ok(p.speeds.goalie, d.top_speed) || !speeds_ok(p.speeds.halfback, d.top_speed) ||
      !speeds_ok(p.speeds.forward, d.top_speed) || !positive(p.speeds.neutral) || p.speeds.neutral > d.top_speed)
    return "role speeds must be positive and at most the top speed";
  const SchemaParams& s = p.schema;
  if (!positive(s.ball_swirl_influence) || !non_negative(s.ball_swirl_safety) || s.ball_swirl_safety >= s.ball_swirl_influence)
    return "ball swirl safety must be below its influence";
  if (!non_negative(s.teammate_safety) || s.teammate_safety >= s.influence_essential ||
      s.teammate_safety >= s.influence_nonessential)
    return "teammate safety must be below both spheres of influence";
  if (!non_negative(s.avoid_gain_essential) || !non_negative(s.avoid_gain_nonessential) || !non_negative(s.goal_gain) ||
      !non_negative(s.noise_gain) || !positive(s.arrive_radius) || !positive(s.home_tolerance) ||
      !positive(s.ball_behind_distance) || !positive(s.align_angle) || s.noise_period_us <= 0)
    return "bad schema gains";
  const CoordinationParams& c = p.coordination;
  if (!positive(c.claim_distance) || c.claim_timeout_us <= 0 || c.claim_refresh_us <= 0 ||
      c.claim_refresh_us >= c.claim_timeout_us || c.position_period_us <= 0 || c.teammate_timeout_us <= 0 ||
      c.search_timeout_us <= 0 || c.ball_memory_us < 0 || !non_negative(c.support_behind) ||
      !non_negative(c.support_side))
    return "bad coordination parameters (the claim refresh must be shorter than the claim timeout)";
  const GoalieSupportParams& g = p.goalie_support;
  if (!positive(g.entry_depth) || g.entry_depth >= f.penalty_box_depth || !non_negative(g.entry_lateral) ||
      g.entry_lateral >= f.penalty_box_width / 2 || !positive(g.guard_offset) || !positive(g.arrive_tolerance) ||
      g.box_time_budget_us <= 0 || g.box_time_budget_us >= g.box_time_limit_us || !non_negative(g.box_hysteresis))
    return "bad goalie support parameters (entry point inside the box, budget under the limit)";
  const PolicyParams& q = p.policy;
  if (q.kind != PolicyKind::none && q.kind != PolicyKind::case_based && q.kind != PolicyKind::utility &&
      q.kind != PolicyKind::cost)
    return "unknown policy kind";
  if (q.proposal_cooldown_us < 0 || q.lost_control_window_us < 0 || !non_negative(q.utility_hysteresis) ||
      q.utility_dwell_us < 0 || !non_negative(q.cost_margin) || !(q.case_trigger_from >= 0.0 && q.case_trigger_from <= 1.0))
    return "bad policy parameters";
  return nullptr;
}

}  // namespace roleswap::behaviours
