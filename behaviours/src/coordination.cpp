#include "roleswap/behaviours/coordination.hpp"

#include <limits>

#include "roleswap/behaviours/schemas.hpp"

namespace roleswap::behaviours {

// ---- hierarchical avoidance ----------------------------------------------------------------------

bool avoids(RoleId me, RoleId other, bool other_has_ball) {
  if (!is_soccer_role(me)) return true;  // a robot without a role keeps out of everyone's way
  if (other_has_ball) return true;       // everyone avoids whoever has the ball
  if (!is_soccer_role(other)) return false;
  return outranks(other, me);            // goalie > halfback > floater > forward
}

Vec2 teammate_avoidance(const WorldModel& w, RoleId me, Essential essential, const Vec2& goal,
                        const SchemaParams& s) {
  Vec2 sum = Vec2::Zero();
  for (RobotId r = 0; r < w.team_size(); ++r) {
    if (!w.fresh(r)) continue;
    const Teammate& t = w.teammate(r);
    if (!avoids(me, t.role, w.claim_current(r))) continue;
    const Vec2 mate = perceive::teammate(w, r);
    if (essential == Essential::yes)
      sum += s.avoid_gain_essential * swirl(mate, goal, s.teammate_safety, s.influence_essential);
    else
      sum += s.avoid_gain_nonessential * linear_repulsion(mate, s.teammate_safety, s.influence_nonessential);
  }
  return sum;
}

// ---- ball claiming ------------------------------------------------------------------------------------

bool may_claim(RoleId me, bool acquiring, double ball_distance, const WorldModel& w,
               const CoordinationParams& c) {
  if (!is_soccer_role(me) || !acquiring || !w.ball_known() || !(ball_distance <= c.claim_distance)) return false;
  for (RobotId r = 0; r < w.team_size(); ++r) {
    if (!w.claim_current(r)) continue;
    const RoleId other = w.teammate(r).claim_role;
    // A higher-ranked claim wins; equal ranks (only possible in a stale view) go to the lower id.
    if (outranks(other, me) || (other == me && r < w.self())) return false;
  }
  return true;
}

// ---- homebases ----------------------------------------------------------------------------------------

Side halfback_side_after(Side goalie_entry, Side current) {
  return goalie_entry == Side::centre ? current : opposite(goalie_entry);
}

namespace {
std::size_t nearest_index(const std::array<Vec2, 3>& points, const Vec2& p) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < points.size(); ++i)
    if ((points[i] - p).squaredNorm() < (points[best] - p).squaredNorm()) best = i;
  return best;
}
}  // namespace

Vec2 forward_homebase(const Field& f, const Vec2& me) {
  const auto homes = f.forward_homes();
  return homes[nearest_index(homes, me)];
}

Vec2 floater_homebase(const Field& f, SubRole sub, const Vec2& me, const std::optional<Vec2>& halfback,
                      const std::optional<Vec2>& forward) {
  if (sub == SubRole::halfback) {
    const Vec2 l = f.halfback_home(Side::left), r = f.halfback_home(Side::right);
    const Vec2 ref = halfback ? *halfback : me;
    const bool left_farther = (l - ref).squaredNorm() >= (r - ref).squaredNorm();
    if (halfback) return left_farther ? l : r;
    return left_farther ? r : l;  // no halfback known: the nearest to itself
  }
  const auto homes = f.forward_homes();
  const std::size_t taken = forward ? nearest_index(homes, *forward) : homes.size();
  std::size_t best = homes.size();
  for (std::size_t i = 0; i < homes.size(); ++i) {
    if (i == taken) continue;
    if (best == homes.size() || (homes[i] - me).squaredNorm() < (homes[best] - me).squaredNorm()) best = i;
  }
  return homes[best];
}

// ---- floater sub-role -----------------------------------------------------------------------------

SubRole floater_sub_role(const Field& f, const std::optional<Vec2>& ball, bool halfback_has_ball,
                         const std::optional<Vec2>& halfback_position, SubRole previous) {
  if (halfback_has_ball && halfback_position && !f.in_defensive_zone(*halfback_position)) return SubRole::halfback;
  if (!ball) return previous;
  return f.in_offensive_zone(*ball) ? SubRole::forward : SubRole::halfback;
}

// ---- offensive support ----------------------------------------------------------------------------

bool supports(RoleId me, SubRole sub, RoleId holder) {
  if (me == role::forward) return holder == role::floater || holder == role::halfback;
  if (me == role::floater) return sub == SubRole::forward && holder == role::forward;
  return false;
}

Vec2 support_point(const Field& f, const Vec2& holder, double holder_heading, const Vec2& me,
                   const CoordinationParams& c) {
  const Vec2 ahead(std::cos(holder_heading), std::sin(holder_heading));
  const Vec2 left = left_perpendicular(ahead);
  const double side = cross(ahead, me - holder) >= 0.0 ? 1.0 : -1.0;  // stay on the side it is on
  const Vec2 p = holder - c.support_behind * ahead + side * c.support_side * left;
  Rect inside = f.bounds();
  const double keep_off_wall = 0.3;
  inside.min_x += keep_off_wall;
  inside.max_x -= keep_off_wall;
  inside.min_y += keep_off_wall;
  inside.max_y -= keep_off_wall;
  return inside.clamp(p);
}

// ---- goalie's box messages ----------------------------------------------------------------------------

std::optional<GoalieMessage> PenaltyBoxWatcher::update(const Vec2& position, RobotId self, TimeUs now) {
  const Rect box = field_.penalty_box();
  Rect outer = box, inner = box;
  outer.min_x -= 10.0;  // behind the goal line still counts as in the box
  outer.max_x += hysteresis_;
  outer.min_y -= hysteresis_;
  outer.max_y += hysteresis_;
  inner.min_x -= 10.0;
  inner.max_x -= hysteresis_;
  inner.min_y += hysteresis_;
  inner.max_y -= hysteresis_;
  if (!initialised_) {
    initialised_ = true;
    inside_ = box.contains(position) || position.x() < box.min_x;
    return std::nullopt;
  }
  if (inside_ && !outer.contains(position)) {
    inside_ = false;
    return GoalieMessage{now, self, GoalieAction::leaving, field_.side_of(position)};
  }
  if (!inside_ && inner.contains(position)) {
    inside_ = true;
    return GoalieMessage{now, self, GoalieAction::entering, field_.side_of(position)};
  }
  return std::nullopt;
}

// ---- goalie support ----------------------------------------------------------------------------------

std::string_view to_string(SupportState s) {
  switch (s) {
    case SupportState::inactive: return "inactive";
    case SupportState::to_entry: return "to_entry";
    case SupportState::crossing: return "crossing";
    case SupportState::guarding: return "guarding";
    case SupportState::intercepting: return "intercepting";
  }
  return "?";
}

void GoalieSupport::on_goalie_message(const GoalieMessage& m, const Vec2& my_position, TimeUs now) {
  if (m.behaviour == GoalieAction::entering) {
    state_ = SupportState::inactive;
    return;
  }
  if (state_ != SupportState::inactive) return;  // already supporting: a repeated exit changes nothing
  entry_side_ = m.side != Side::centre ? opposite(m.side) : (my_position.y() >= 0.0 ? Side::left : Side::right);
  state_ = SupportState::to_entry;
  in_box_ = field_.penalty_box().contains(my_position);
  box_entered_ = now;
}

Vec2 GoalieSupport::entry_point() const {
  return {-field_.half_length() + p_.entry_depth, side_sign(entry_side_) * p_.entry_lateral};
}
Vec2 GoalieSupport::guard_point() const {
  return {-field_.half_length() + field_.params().penalty_box_depth + p_.guard_offset, 0.0};
}
Vec2 GoalieSupport::target() const {
  return state_ == SupportState::to_entry ? entry_point() : guard_point();
}

void GoalieSupport::update(const Vec2& my_position, const std::optional<Vec2>& ball, TimeUs now) {
  const bool in_box = field_.penalty_box().contains(my_position);
  if (in_box && !in_box_) box_entered_ = now;
  in_box_ = in_box;
  const bool over_budget = time_in_box(now) >= p_.box_time_budget_us;
  switch (state_) {
    case SupportState::inactive: return;
    case SupportState::to_entry:
      if ((my_position - entry_point()).norm() <= p_.arrive_tolerance) state_ = SupportState::crossing;
      break;
    case SupportState::crossing:
      if ((my_position - guard_point()).norm() <= p_.arrive_tolerance || over_budget) state_ = SupportState::guarding;
      break;
    case SupportState::guarding:
      if (ball && field_.goalie_zone().contains(*ball) && !over_budget) state_ = SupportState::intercepting;
      break;
    case SupportState::intercepting:
      if (!ball || !field_.goalie_zone().contains(*ball) || over_budget) state_ = SupportState::guarding;
      break;
  }
}

}  // namespace roleswap::behaviours
