// The team rules of sections V and VI as small pure functions and two state machines: hierarchical
// avoidance, ball claiming, homebase selection, the floater's sub-role, offensive support, the
// goalie's penalty-box messages and the halfback's goalie support (Fig. 4).
#pragma once

#include <optional>

#include "roleswap/behaviours/field.hpp"
#include "roleswap/behaviours/messages.hpp"
#include "roleswap/behaviours/roles.hpp"
#include "roleswap/behaviours/world_model.hpp"

namespace roleswap::behaviours {

// ---- hierarchical teammate avoidance (V.A, VI.A) -------------------------------------------------

/// Whether a player in role `me` avoids a teammate in role `other`: everyone avoids the goalie, the
/// floater avoids the halfback, the forward avoids the halfback and the floater, and everyone avoids
/// whoever has the ball. A robot without a role avoids everyone; nobody avoids it.
bool avoids(RoleId me, RoleId other, bool other_has_ball);

/// Essential behaviours (acquiring, pushing) swirl around teammates with little weight and a small
/// sphere of influence; non-essential ones (going home, supporting) are linearly repelled with more.
enum class Essential : bool { no = false, yes = true };

/// The sum of the avoidance schemas for every fresh teammate that `me` avoids, egocentric.
/// `goal` (egocentric) is where an essential behaviour is heading: the swirls turn towards it.
Vec2 teammate_avoidance(const WorldModel& w, RoleId me, Essential essential, const Vec2& goal,
                        const SchemaParams& s);

// ---- ball claiming (VI.B) ------------------------------------------------------------------------

/// A player may claim the ball when it is acquiring it, within claim_distance of it, and no fresh
/// teammate of higher rank claims it (a higher-ranked claim takes the ball from a lower-ranked one).
bool may_claim(RoleId me, bool acquiring, double ball_distance, const WorldModel& w,
               const CoordinationParams& c);

// ---- homebase selection (V.B) ----------------------------------------------------------------------

/// The halfback's side after the goalie entered the box on `goalie_entry`: the opposite side;
/// a centre entry leaves the side as it was.
Side halfback_side_after(Side goalie_entry, Side current);
/// The forward's homebase: the nearest of the centre spot and the far-left and far-right penalty spots.
Vec2 forward_homebase(const Field& f, const Vec2& me);
/// The floater's homebase. As a halfback: the halfback homebase farthest from the true halfback
/// (the nearest to itself if the halfback is unknown). As a forward: the forward homebase nearest to
/// itself that is not the one nearest to the true forward (simply the nearest if it is unknown).
Vec2 floater_homebase(const Field& f, SubRole sub, const Vec2& me, const std::optional<Vec2>& halfback,
                      const std::optional<Vec2>& forward);

// ---- the floater's sub-role (IV) -------------------------------------------------------------------

/// Forward while the ball is in the offensive zone; halfback while it is in the defensive zone, or
/// when the true halfback has the ball outside the defensive zone. Unknown ball: no change.
SubRole floater_sub_role(const Field& f, const std::optional<Vec2>& ball, bool halfback_has_ball,
                         const std::optional<Vec2>& halfback_position, SubRole previous);

// ---- offensive support (VI.C) ----------------------------------------------------------------------

/// Whether `me` (playing `sub` if it is the floater) moves in to support a teammate in role `holder`
/// that has the ball: the forward supports the floater and the halfback; the floater, playing
/// forward, supports the forward. Nobody else supports.
bool supports(RoleId me, SubRole sub, RoleId holder);
/// Just behind and to one side of the holder (its heading gives "behind"), on the side the
/// supporter already is, kept inside the field.
Vec2 support_point(const Field& f, const Vec2& holder, double holder_heading, const Vec2& me,
                   const CoordinationParams& c);

// ---- the goalie's penalty-box messages (VI.C) ------------------------------------------------------

/// Watches the goalie's own position and says when it leaves or enters the penalty box, and on which
/// side (with a little hysteresis so that noise on the line does not chatter).
class PenaltyBoxWatcher {
 public:
  PenaltyBoxWatcher(const Field& f, double hysteresis) : field_(f), hysteresis_(hysteresis) {}
  std::optional<GoalieMessage> update(const Vec2& position, RobotId self, TimeUs now);
  bool inside() const { return inside_; }

 private:
  Field field_;
  double hysteresis_;
  bool initialised_ = false;
  bool inside_ = true;
};

// ---- goalie support by the halfback (VI.C, Fig. 4) ---------------------------------------------------

enum class SupportState : std::uint8_t {
  inactive = 0,   ///< plain halfback
  to_entry,       ///< going to the goal on the side opposite the goalie's exit
  crossing,       ///< moving through the penalty box to just in front of it
  guarding,       ///< in front of the box: search for and track the ball
  intercepting,   ///< the ball is in the goalie's danger zone: acquire it and clear it
};

std::string_view to_string(SupportState s);

class GoalieSupport {
 public:
  GoalieSupport(const Field& f, const GoalieSupportParams& p) : field_(f), p_(p) {}

  /// A goalie message: leaving starts support from the opposite side (a centre exit: from the side
  /// the halfback is on); entering ends it.
  void on_goalie_message(const GoalieMessage& m, const Vec2& my_position, TimeUs now);
  /// Advances the machine from the halfback's position and the ball.
  void update(const Vec2& my_position, const std::optional<Vec2>& ball, TimeUs now);
  /// Ends support (the robot stopped being the halfback).
  void cancel() { state_ = SupportState::inactive; }

  SupportState state() const { return state_; }
  bool active() const { return state_ != SupportState::inactive; }
  Side entry_side() const { return entry_side_; }
  /// Where the current state drives to (entry point, guard point).
  Vec2 target() const;
  Vec2 entry_point() const;
  Vec2 guard_point() const;
  /// How long the halfback has been inside the penalty box without a break (0 when outside).
  TimeUs time_in_box(TimeUs now) const { return in_box_ ? now - box_entered_ : 0; }

 private:
  Field field_;
  GoalieSupportParams p_;
  SupportState state_ = SupportState::inactive;
  Side entry_side_ = Side::left;
  bool in_box_ = false;
  TimeUs box_entered_ = 0;
};

}  // namespace roleswap::behaviours
