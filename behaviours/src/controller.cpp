#include "roleswap/behaviours/controller.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace roleswap::behaviours {

std::string_view to_string(PlayState s) {
  switch (s) {
    case PlayState::search: return "search";
    case PlayState::track: return "track";
    case PlayState::acquire: return "acquire";
    case PlayState::push: return "push";
    case PlayState::dribble: return "dribble";
    case PlayState::return_home: return "return_home";
    case PlayState::support: return "support";
    case PlayState::goalie_support: return "goalie_support";
    case PlayState::neutral: return "neutral";
  }
  return "?";
}

namespace {

const BehaviourParams& validated(const BehaviourParams& p, RobotId self) {
  if (const char* why = check_params(p)) throw std::invalid_argument(std::string("BehaviourParams: ") + why);
  if (self >= p.team_size) throw std::invalid_argument("RobotController: robot id outside the team");
  return p;
}

std::string_view support_state_name(SupportState s) {
  switch (s) {
    case SupportState::inactive: return "goalie_support.inactive";
    case SupportState::to_entry: return "goalie_support.to_entry";
    case SupportState::crossing: return "goalie_support.crossing";
    case SupportState::guarding: return "goalie_support.guarding";
    case SupportState::intercepting: return "goalie_support.intercepting";
  }
  return "goalie_support.?";
}

bool has_ball_states(PlayState s) {
  return s == PlayState::acquire || s == PlayState::push || s == PlayState::dribble || s == PlayState::support;
}

}  // namespace

RobotController::RobotController(const BehaviourParams& params, RobotId self, std::uint64_t seed)
    : p_(validated(params, self)),
      field_(p_.field),
      self_(self),
      world_(p_, self),
      support_(field_, p_.goalie_support),
      box_watcher_(field_, p_.goalie_support.box_hysteresis),
      noise_(seed ^ (0x6E6F697365ull + self), p_.schema.noise_period_us),
      policy_(make_policy(p_)) {}

const RoleSpeeds& RobotController::speeds_for(RoleId role) const {
  if (role == role::goalie) return p_.speeds.goalie;
  if (role == role::halfback) return p_.speeds.halfback;
  return p_.speeds.forward;
}

double RobotController::ball_distance() const {
  if (!world_.ball_known()) return std::numeric_limits<double>::infinity();
  return (world_.ball() - world_.pose().position).norm();
}

ControlOutput RobotController::step(const Perception& perception, RoleId current_role,
                                    std::span<const CoordinationMessage> inbox, TimeUs now) {
  ControlOutput out;
  RoleId role = current_role;
  if (!is_soccer_role(role) && role != kNoRole) {
    ++stats_.bad_role;
    role = kNoRole;
  }
  if (!world_.perceive(perception, role, now)) ++stats_.bad_perception;
  if (!started_ || role != role_) on_role_change(role, now);

  for (const CoordinationMessage& m : inbox) {
    Verdict v = world_.receive(m, now);
    if (v == Verdict::accepted) {
      if (const auto* g = std::get_if<GoalieMessage>(&m)) {
        // Only the goalie sends goalie messages; one from a known non-goalie is refused.
        const RoleId sender_role = world_.teammate(g->robot).role;
        if (is_soccer_role(sender_role) && sender_role != role::goalie)
          v = Verdict::bad_value;
        else
          on_goalie_message(*g, now);
      }
    }
    if (v == Verdict::accepted) {
      ++stats_.messages_accepted;
    } else {
      ++stats_.messages_rejected;
      ++stats_.rejected_by_reason[static_cast<std::size_t>(v)];
    }
  }

  const bool scoop = world_.ball_in_scoop();
  if (had_scoop_ && !scoop) lost_control_at_ = now;
  had_scoop_ = scoop;

  Behaviour b;
  if (role == role::goalie)
    b = play_goalie(now);
  else if (role == role::halfback && support_.active())
    b = play_goalie_support(now);
  else if (is_soccer_role(role))
    b = play_field(role, now);
  else
    b = play_neutral(now);

  // Ball claiming (VI.B): have-ball true while claiming (refreshed), false once when it stops.
  const bool claim = p_.features.ball_claiming && may_claim(role, b.acquiring, ball_distance(), world_, p_.coordination);
  if (claim && (!claiming_ || now - last_claim_sent_ >= p_.coordination.claim_refresh_us)) {
    out.messages.push_back(HaveBallMessage{now, self_, true, role});
    last_claim_sent_ = now;
  } else if (!claim && claiming_) {
    out.messages.push_back(HaveBallMessage{now, self_, false, role});
  }
  claiming_ = claim;

  if (!sent_position_ || now - last_position_sent_ >= p_.coordination.position_period_us) {
    const Pose& pose = world_.pose();
    out.messages.push_back(PositionMessage{now, self_, pose.position, pose.heading, role});
    last_position_sent_ = now;
    sent_position_ = true;
  }
  if (role == role::goalie) {
    if (auto g = box_watcher_.update(world_.pose().position, self_, now)) out.messages.push_back(*g);
  }

  // Dynamic role assignment: the configured policy may propose; the host hands it to the protocol.
  const bool cooled_down = last_proposal_at_ == INT64_MIN || now - last_proposal_at_ >= p_.policy.proposal_cooldown_us;
  if (policy_ && is_soccer_role(role) && cooled_down) {
    const TeamView view = make_team_view(world_, role);
    const bool lost = lost_control_at_ != INT64_MIN && now - lost_control_at_ <= p_.policy.lost_control_window_us;
    const PolicyInput in{view, role, lost, now};
    if (auto proposal = policy_->propose(in); proposal && valid_proposal(*proposal, view.roles, view.team_size)) {
      out.proposal = proposal;
      last_proposal_at_ = now;
      ++stats_.proposals;
    }
  }

  switch (b.motion) {
    case Motion::follow: out.drive = follow_vector(b.desired, b.speed_limit, p_.drive); break;
    case Motion::face: out.drive = turn_towards(b.bearing, p_.drive); break;
    case Motion::search: out.drive = search_rotation(search_direction_, p_.drive); break;
    case Motion::stop: out.drive = wheel_command(0.0, 0.0, p_.drive); break;
  }
  out.desired = b.desired;
  out.state = b.state;
  out.playing_as = b.playing_as;
  out.claims_ball = claim;
  return out;
}

void RobotController::on_role_change(RoleId role, TimeUs now) {
  if (!started_) halfback_side_ = world_.pose().position.y() >= 0.0 ? Side::left : Side::right;
  started_ = true;
  role_ = role;
  if (role != role::halfback) support_.cancel();
  if (role == role::floater) {
    const auto ball = world_.ball_known() ? std::optional<Vec2>(world_.ball()) : std::nullopt;
    sub_role_ = behaviours::floater_sub_role(field_, ball, false, std::nullopt, SubRole::halfback);
  }
  fsm_.reset(is_soccer_role(role) ? PlayState::search : PlayState::neutral, now);
  choose_homebase(role);
}

void RobotController::on_goalie_message(const GoalieMessage& m, TimeUs now) {
  if (m.behaviour == GoalieAction::entering) {
    halfback_side_ = halfback_side_after(m.side, halfback_side_);
    if (role_ == role::halfback && support_.active()) {
      support_.on_goalie_message(m, world_.pose().position, now);
      fsm_.transition(PlayState::return_home, now);
    }
    if (role_ == role::halfback) choose_homebase(role_);
    return;
  }
  if (role_ != role::halfback || !p_.features.goalie_support) return;
  support_.on_goalie_message(m, world_.pose().position, now);
  if (support_.active()) fsm_.transition(PlayState::goalie_support, now);
}

void RobotController::choose_homebase(RoleId role) {
  const Vec2 me = world_.pose().position;
  switch (role) {
    case role::goalie: home_ = field_.goalie_home(); break;
    case role::halfback: home_ = field_.halfback_home(halfback_side_); break;
    case role::forward: home_ = forward_homebase(field_, me); break;
    case role::floater: {
      const RobotId h = world_.teammate_in_role(role::halfback);
      const RobotId f = world_.teammate_in_role(role::forward);
      home_ = floater_homebase(field_, sub_role_, me,
                               h != kNoRobot ? std::optional<Vec2>(world_.teammate(h).position) : std::nullopt,
                               f != kNoRobot ? std::optional<Vec2>(world_.teammate(f).position) : std::nullopt);
      break;
    }
    default: home_ = me; break;
  }
}

Vec2 RobotController::avoid_teammates(Essential e, const Vec2& goal) const {
  // Flat avoidance (hierarchy off): avoid as a robot without a role does, that is everyone.
  return avoid_teammates_as(p_.features.hierarchical_avoidance ? role_ : kNoRole, e, goal);
}

Vec2 RobotController::avoid_teammates_as(RoleId as, Essential e, const Vec2& goal) const {
  if (!p_.features.teammate_avoidance) return Vec2::Zero();
  return teammate_avoidance(world_, as, e, goal, p_.schema);
}

// ---- assemblages ----------------------------------------------------------------------------------

RobotController::Behaviour RobotController::acquire(const Vec2& target_world, double speed, Essential e,
                                                    RoleId playing) {
  const SchemaParams& s = p_.schema;
  const Vec2 ball = perceive::ball(world_);
  const Vec2 target = perceive::point(world_, target_world);
  Vec2 dir = target - ball;
  dir = dir.norm() > 1e-9 ? Vec2(dir.normalized()) : Vec2(1.0, 0.0);
  const Vec2 behind = ball - s.ball_behind_distance * dir;
  // Behind the ball when the ball lies ahead of us along the ball-to-target direction.
  const double off_line = std::atan2(cross(ball, dir), ball.dot(dir));
  Assemblage a;
  Vec2 heading_for = ball;
  if (std::fabs(off_line) < s.align_angle || ball.norm() < 1e-9) {
    a.add(move_to(ball), s.goal_gain);
  } else {
    heading_for = behind;
    a.add(move_to(behind), s.goal_gain);
    a.add(swirl(ball, behind, s.ball_swirl_safety, s.ball_swirl_influence), s.ball_swirl_gain);
  }
  a.add(avoid_teammates(e, heading_for), 1.0);
  Behaviour b;
  b.motion = Motion::follow;
  b.desired = clamp_norm(a.sum(), 1.0);
  b.speed_limit = speed;
  b.acquiring = true;
  b.playing_as = playing;
  return b;
}

RobotController::Behaviour RobotController::push_to(const Vec2& target_world, double speed, RoleId playing) {
  const SchemaParams& s = p_.schema;
  const Vec2 target = perceive::point(world_, target_world);
  Assemblage a;
  a.add(move_to(target), s.goal_gain);
  a.add(avoid_teammates(Essential::yes, target), 1.0);
  Behaviour b;
  b.motion = Motion::follow;
  b.desired = clamp_norm(a.sum(), 1.0);
  b.speed_limit = speed;
  b.acquiring = true;
  b.playing_as = playing;
  return b;
}

RobotController::Behaviour RobotController::go_to(const Vec2& target_world, double speed, TimeUs now,
                                                  RoleId playing) {
  const SchemaParams& s = p_.schema;
  const Vec2 target = perceive::point(world_, target_world);
  Assemblage a;
  a.add(linear_attraction(target, 0.5 * s.home_tolerance, s.arrive_radius), s.goal_gain);
  a.add(avoid_teammates(Essential::no, target), 1.0);
  if (target.norm() > s.arrive_radius) a.add(noise_.sample(now), s.noise_gain);
  Behaviour b;
  b.desired = clamp_norm(a.sum(), 1.0);
  b.speed_limit = speed;
  b.playing_as = playing;
  if (b.desired.norm() > 0.05) {
    b.motion = Motion::follow;
  } else {
    b = look(now, playing);
  }
  return b;
}

RobotController::Behaviour RobotController::look(TimeUs, RoleId playing) {
  Behaviour b;
  b.playing_as = playing;
  const Vec2 away = avoid_teammates(Essential::no, Vec2::Zero());
  if (away.norm() > 0.3) {  // a teammate we must avoid is too close: back off before turning
    b.motion = Motion::follow;
    b.desired = clamp_norm(away, 1.0);
    b.speed_limit = is_soccer_role(playing) ? speeds_for(playing).travel : p_.speeds.neutral;
    return b;
  }
  if (world_.ball_known()) {
    const Vec2 ball = perceive::ball(world_);
    b.motion = Motion::face;
    b.bearing = std::atan2(ball.y(), ball.x());
    search_direction_ = b.bearing >= 0.0 ? 1 : -1;  // when it is lost, search the way it went
  } else {
    b.motion = Motion::search;
  }
  return b;
}

// ---- the goalie (IV) -------------------------------------------------------------------------------

RobotController::Behaviour RobotController::play_goalie(TimeUs now) {
  const Rect zone = field_.goalie_zone();
  const RoleSpeeds& sp = p_.speeds.goalie;
  const bool known = world_.ball_known();
  const Vec2 ball = world_.ball();
  const Vec2 me = world_.pose().position;
  const bool in_zone = known && zone.contains(ball);
  const bool scoop = world_.ball_in_scoop();
  // Transitions chain within one step (search -> acquire -> push) until the state is stable.
  for (int hop = 0; hop < 4; ++hop) {
  const bool at_home = (me - home_).norm() <= p_.schema.home_tolerance;
  const bool near_home = (me - home_).norm() <= 2.0 * p_.schema.home_tolerance;
  PlayState next = fsm_.state();
  switch (fsm_.state()) {
    case PlayState::acquire:
      if (scoop) next = PlayState::push;
      else if (!in_zone) next = PlayState::return_home;
      break;
    case PlayState::push:
      if (!scoop) next = in_zone ? PlayState::acquire : PlayState::return_home;
      else if (!in_zone || !zone.contains(me)) next = PlayState::return_home;  // cleared to the zone boundary
      break;
    case PlayState::return_home:
      if (in_zone) next = scoop ? PlayState::push : PlayState::acquire;
      else if (at_home) next = known ? PlayState::track : PlayState::search;
      break;
    case PlayState::search:
      if (in_zone) next = PlayState::acquire;
      else if (known) next = near_home ? PlayState::track : PlayState::return_home;
      else if (fsm_.time_in_state(now) > p_.coordination.search_timeout_us && !at_home) next = PlayState::return_home;
      break;
    case PlayState::track:
      if (in_zone) next = PlayState::acquire;
      else if (!known) next = PlayState::search;
      else if (!near_home) next = PlayState::return_home;
      break;
    default: next = PlayState::search; break;
  }
  if (!fsm_.transition(next, now)) break;
  if (next == PlayState::return_home) choose_homebase(role::goalie);
  }

  Behaviour b;
  switch (fsm_.state()) {
    case PlayState::acquire: b = acquire(field_.their_goal(), sp.acquire, Essential::yes, role::goalie); break;
    case PlayState::push: {
      const Vec2 boundary(zone.max_x + 0.5, std::fmin(std::fmax(ball.y(), zone.min_y), zone.max_y));
      b = push_to(boundary, sp.dribble, role::goalie);
      break;
    }
    case PlayState::return_home: b = go_to(home_, sp.travel, now, role::goalie); break;
    default: b = look(now, role::goalie); break;
  }
  b.state = to_string(fsm_.state());
  return b;
}

// ---- halfback, floater, forward (IV, V, VI) ---------------------------------------------------------

RobotController::Behaviour RobotController::play_field(RoleId role, TimeUs now) {
  const bool known = world_.ball_known();
  const Vec2 ball = world_.ball();
  const Vec2 me = world_.pose().position;
  const std::optional<Vec2> ball_opt = known ? std::optional<Vec2>(ball) : std::nullopt;

  SubRole sub = role == role::halfback ? SubRole::halfback : SubRole::forward;
  if (role == role::floater) {
    const RobotId h = world_.teammate_in_role(role::halfback);
    const bool h_has_ball = h != kNoRobot && world_.claim_current(h);
    const std::optional<Vec2> h_pos = h != kNoRobot ? std::optional<Vec2>(world_.teammate(h).position) : std::nullopt;
    const SubRole was = sub_role_;
    sub_role_ = behaviours::floater_sub_role(field_, ball_opt, h_has_ball, h_pos, sub_role_);
    sub = sub_role_;
    if (sub != was) choose_homebase(role);
  }
  const RoleId playing = role == role::floater ? (sub == SubRole::halfback ? role::halfback : role::forward) : role;
  const RoleSpeeds& sp = speeds_for(playing);
  const Rect zone = field_.zone_of(sub);
  const bool in_zone = known && zone.contains(ball);
  const bool scoop = world_.ball_in_scoop();

  const RobotId holder = p_.features.ball_claiming ? world_.claim_holder() : kNoRobot;
  const RoleId holder_role = holder != kNoRobot ? world_.teammate(holder).claim_role : kNoRole;
  const bool holder_outranks = holder != kNoRobot && outranks(holder_role, role);
  const bool support = p_.features.offensive_support && holder != kNoRobot && supports(role, sub, holder_role) &&
                       (!claiming_ || holder_outranks);
  const bool yield = holder_outranks && !support;

  // Transitions chain within one step (search -> acquire -> push) until the state is stable.
  for (int hop = 0; hop < 4; ++hop) {
  const bool at_home = (me - home_).norm() <= p_.schema.home_tolerance;
  const PlayState s = fsm_.state();
  PlayState next = s;
  if (support) {
    next = PlayState::support;
  } else if (yield) {
    if (has_ball_states(s)) next = PlayState::return_home;  // a higher-ranked teammate has the ball
  } else {
    switch (s) {
      case PlayState::support: next = in_zone ? PlayState::acquire : known ? PlayState::track : PlayState::search; break;
      case PlayState::push:
        if (!scoop) {
          next = in_zone ? PlayState::acquire
                 : role == role::halfback ? PlayState::return_home
                 : known ? PlayState::track : PlayState::search;
        } else if (role == role::halfback && !zone.contains(me)) {
          next = PlayState::dribble;  // past its zone with the ball still in the scoop: keep going
        } else if (role != role::halfback && !in_zone) {
          next = PlayState::return_home;
        }
        break;
      case PlayState::dribble:
        if (!scoop) next = PlayState::return_home;  // returns home only when it loses control
        break;
      case PlayState::acquire:
        if (scoop) next = PlayState::push;
        else if (!in_zone) next = known ? PlayState::track : PlayState::search;
        break;
      case PlayState::return_home:
        if (in_zone) next = scoop ? PlayState::push : PlayState::acquire;
        else if (at_home) next = known ? PlayState::track : PlayState::search;
        break;
      case PlayState::search:
        if (in_zone) next = PlayState::acquire;
        else if (known) next = PlayState::track;
        else if (fsm_.time_in_state(now) > p_.coordination.search_timeout_us) next = PlayState::return_home;
        break;
      case PlayState::track:
        if (in_zone) next = PlayState::acquire;
        else if (!known) next = PlayState::search;
        break;
      default: next = PlayState::search; break;
    }
  }
  if (!fsm_.transition(next, now)) break;
  if (next == PlayState::return_home) choose_homebase(role);
  }

  Behaviour b;
  switch (fsm_.state()) {
    case PlayState::support: {
      if (holder == kNoRobot) {  // cannot happen (support implies a holder); stay safe anyway
        b = look(now, playing);
        break;
      }
      const Teammate& t = world_.teammate(holder);
      const Vec2 holder_pos = world_.fresh(holder) ? t.position : ball;
      const double heading = world_.fresh(holder) ? t.heading : 0.0;
      b = go_to(support_point(field_, holder_pos, heading, me, p_.coordination), sp.travel, now, playing);
      break;
    }
    case PlayState::acquire: b = acquire(field_.their_goal(), sp.acquire, Essential::yes, playing); break;
    case PlayState::push:
    case PlayState::dribble: b = push_to(field_.their_goal(), sp.dribble, playing); break;
    case PlayState::return_home: b = go_to(home_, sp.travel, now, playing); break;
    default: b = look(now, playing); break;
  }
  b.state = to_string(fsm_.state());
  return b;
}

// ---- goalie support by the halfback (VI.C, Fig. 4) -------------------------------------------------------

RobotController::Behaviour RobotController::play_goalie_support(TimeUs now) {
  const Vec2 me = world_.pose().position;
  const std::optional<Vec2> ball = world_.ball_known() ? std::optional<Vec2>(world_.ball()) : std::nullopt;
  support_.update(me, ball, now);
  const RoleSpeeds& sp = p_.speeds.halfback;
  Behaviour b;
  switch (support_.state()) {
    case SupportState::to_entry:
    case SupportState::crossing: b = go_to(support_.target(), sp.travel, now, role::halfback); break;
    case SupportState::guarding:
      if ((me - support_.guard_point()).norm() > 2.0 * p_.goalie_support.arrive_tolerance)
        b = go_to(support_.guard_point(), sp.travel, now, role::halfback);
      else
        b = look(now, role::halfback);
      break;
    case SupportState::intercepting:
      if (world_.ball_in_scoop()) {
        const Rect zone = field_.goalie_zone();
        b = push_to(Vec2(zone.max_x + 0.5, world_.ball().y()), sp.dribble, role::halfback);
      } else {
        b = acquire(field_.their_goal(), sp.acquire, Essential::yes, role::halfback);
      }
      break;
    case SupportState::inactive: b = look(now, role::halfback); break;
  }
  b.state = support_state_name(support_.state());
  return b;
}

// ---- no role: the safe neutral behaviour --------------------------------------------------------------

RobotController::Behaviour RobotController::play_neutral(TimeUs now) {
  (void)now;
  const SchemaParams& s = p_.schema;
  const Vec2 me = world_.pose().position;
  Vec2 target = me;
  if (field_.in_offensive_zone(me)) target.x() = -0.5;  // back off towards our half
  const Rect box = field_.penalty_box();
  if (box.contains(me)) target = Vec2(box.max_x + 0.6, me.y());  // never loiter in our penalty box
  const Vec2 t = perceive::point(world_, target);
  Assemblage a;
  a.add(linear_attraction(t, 0.5 * s.home_tolerance, s.arrive_radius), s.goal_gain);
  a.add(avoid_teammates_as(kNoRole, Essential::no, t), 1.0);  // avoids everyone
  if (world_.ball_known()) a.add(linear_repulsion(perceive::ball(world_), 0.5, 1.5), 1.0);  // keep off the ball
  Behaviour b;
  b.desired = clamp_norm(a.sum(), 1.0);
  b.speed_limit = p_.speeds.neutral;
  b.playing_as = kNoRole;
  b.acquiring = false;
  if (b.desired.norm() > 0.05) {
    b.motion = Motion::follow;
  } else if (world_.ball_visible()) {
    const Vec2 ball = perceive::ball(world_);
    b.motion = Motion::face;
    b.bearing = std::atan2(ball.y(), ball.x());
  } else {
    b.motion = Motion::stop;
  }
  b.state = to_string(PlayState::neutral);
  return b;
}

}  // namespace roleswap::behaviours
