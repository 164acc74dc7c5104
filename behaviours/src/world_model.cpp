#include "roleswap/behaviours/world_model.hpp"

#include <cmath>

#include "roleswap/behaviours/roles.hpp"

namespace roleswap::behaviours {

namespace {
bool role_ok(RoleId r) { return is_soccer_role(r) || r == kNoRole; }
}  // namespace

WorldModel::WorldModel(const BehaviourParams& p, RobotId self)
    : c_(p.coordination), scoop_ball_offset_(p.schema.ball_behind_distance * 0.5), self_(self), team_size_(p.team_size) {}

bool WorldModel::perceive(const Perception& in, RoleId role, TimeUs now) {
  now_ = now;
  role_ = role;
  bool pose_ok = finite(in.pose.position) && std::isfinite(in.pose.heading);
  if (pose_ok) pose_ = {in.pose.position, wrap_angle(in.pose.heading)};
  in_scoop_ = in.ball_in_scoop;
  const BallPercept& b = in.ball;
  ball_visible_ = b.visible && std::isfinite(b.range) && std::isfinite(b.bearing) && b.range >= 0.0;
  if (ball_visible_) {
    ball_ = to_world(pose_, from_polar(b.range, b.bearing));
    ball_known_ = true;
  } else if (b.remembered && finite(b.last_world) && b.age_us >= 0 &&
             b.age_us <= c_.ball_memory_us) {
    ball_ = b.last_world;
    ball_known_ = true;
  } else {
    ball_known_ = false;
  }
  if (in_scoop_ && !ball_known_) {
    // The ball is in the scoop even if the camera lost it: it sits just ahead of the robot.
    ball_ = to_world(pose_, Vec2(scoop_ball_offset_, 0.0));
    ball_known_ = true;
  }
  return pose_ok;
}

Verdict WorldModel::receive(const CoordinationMessage& m, TimeUs now) {
  const RobotId from = sender(m);
  if (from == self_) return Verdict::from_self;
  if (from >= team_size_) return Verdict::unknown_robot;
  Teammate& t = mates_[from];
  if (const auto* pm = std::get_if<PositionMessage>(&m)) {
    if (!finite(pm->position) || !std::isfinite(pm->heading) || !role_ok(pm->role)) return Verdict::bad_value;
    if (t.heard && pm->time < t.sent_at) return Verdict::stale;
    t.heard = true;
    t.heard_at = now;
    t.sent_at = pm->time;
    t.position = pm->position;
    t.heading = wrap_angle(pm->heading);
    t.role = pm->role;
    return Verdict::accepted;
  }
  if (const auto* hb = std::get_if<HaveBallMessage>(&m)) {
    if (!role_ok(hb->role)) return Verdict::bad_value;
    if (t.claim_heard && hb->time < t.claim_sent_at) return Verdict::stale;
    t.claim_heard = true;
    t.claims_ball = hb->have_ball;
    t.claim_at = now;
    t.claim_sent_at = hb->time;
    t.claim_role = hb->role;
    if (is_soccer_role(hb->role)) t.role = hb->role;
    return Verdict::accepted;
  }
  const auto& gm = std::get<GoalieMessage>(m);
  if (gm.behaviour != GoalieAction::leaving && gm.behaviour != GoalieAction::entering) return Verdict::bad_value;
  if (gm.side != Side::left && gm.side != Side::right && gm.side != Side::centre) return Verdict::bad_value;
  return Verdict::accepted;
}

bool WorldModel::fresh(RobotId r) const {
  if (r >= team_size_ || r == self_) return false;
  const Teammate& t = mates_[r];
  return t.heard && now_ - t.heard_at <= c_.teammate_timeout_us;
}

bool WorldModel::claim_current(RobotId r) const {
  if (r >= team_size_ || r == self_) return false;
  const Teammate& t = mates_[r];
  return t.claims_ball && now_ - t.claim_at <= c_.claim_timeout_us && is_soccer_role(t.claim_role);
}

RobotId WorldModel::claim_holder() const {
  RobotId best = kNoRobot;
  for (RobotId r = 0; r < team_size_; ++r) {
    if (!claim_current(r)) continue;
    if (best == kNoRobot || outranks(mates_[r].claim_role, mates_[best].claim_role)) best = r;
  }
  return best;
}

RobotId WorldModel::teammate_in_role(RoleId role) const {
  RobotId found = kNoRobot;
  for (RobotId r = 0; r < team_size_; ++r) {
    if (!fresh(r) || mates_[r].role != role) continue;
    // Two robots claiming one role can only be a stale view mid-swap: believe the latest.
    if (found == kNoRobot || mates_[r].heard_at > mates_[found].heard_at) found = r;
  }
  return found;
}

namespace perceive {
Vec2 ball(const WorldModel& w) { return to_ego(w.pose(), w.ball()); }
Vec2 point(const WorldModel& w, const Vec2& world) { return to_ego(w.pose(), world); }
Vec2 our_goal(const WorldModel& w, const FieldParams& f) { return to_ego(w.pose(), Vec2(-f.length / 2, 0.0)); }
Vec2 their_goal(const WorldModel& w, const FieldParams& f) { return to_ego(w.pose(), Vec2(f.length / 2, 0.0)); }
Vec2 teammate(const WorldModel& w, RobotId r) { return to_ego(w.pose(), w.teammate(r).position); }
}  // namespace perceive

}  // namespace roleswap::behaviours
