// Every field and behaviour parameter in one place, with its value and where the value comes from:
// "paper" (Emery, Sikorski, Balch 2001, section given), "rules" (RoboCup middle-size league 2001),
// "Cye" (the robot's maker), or "chosen" (our choice where the paper gives no number).
#pragma once

#include <cstdint>

#include "roleswap/types.hpp"

namespace roleswap::behaviours {

/// The field (world frame: origin at the centre spot, our goal at -x, we attack towards +x, +y is
/// our left).
struct FieldParams {
  double length = 9.0;                ///< m between the goal lines (rules 2001: about 9 m)
  double width = 5.0;                 ///< m between the side walls (rules 2001: about 5 m)
  double goal_width = 2.0;            ///< m (rules 2001)
  double penalty_box_depth = 1.0;     ///< m from the goal line (chosen, close to the 2001 goal area)
  double penalty_box_width = 3.0;     ///< m (chosen, close to the 2001 goal area)
  double penalty_spot_distance = 2.0; ///< m in front of each goal line (paper V.B)
  double penalty_spot_lateral = 1.5;  ///< m from the long axis for left/right spots (chosen)
  double zone_margin = 0.5;           ///< m the danger zones reach past the field lines (paper Fig. 2; value chosen)
  double goalie_zone_depth = 1.5;     ///< m of the goalie's danger zone in front of the goal line (chosen)
  double goalie_zone_half_width = 2.0;///< m half width of the goalie's danger zone (chosen)
  double goalie_home_offset = 0.3;    ///< m in front of the goal line, centre of goal (paper IV "just in front"; value chosen)
  double halfback_home_lateral = 1.25;///< m from the long axis of the halfback homebases (chosen; paper V.B gives "left or right")
  double centre_half_width = 0.5;     ///< m: |y| below this is the "centre" side of goalie messages (chosen)
};

/// The drive unit: a differential drive (Cye).
struct DriveParams {
  double wheel_base = 0.30;      ///< m between the wheels (chosen, close to the Cye)
  double top_speed = 0.91;       ///< m/s of either wheel (Cye: about 0.91 m/s)
  double turn_gain = 2.0;        ///< rad/s of turn per rad of heading error (chosen)
  double max_turn_rate = 3.0;    ///< rad/s (chosen; the wheels allow 2*top_speed/wheel_base)
  double search_turn_rate = 1.2; ///< rad/s while searching by rotating in place (chosen)
  double turn_in_place_angle = 1.2; ///< rad: beyond this heading error the robot turns without driving (chosen)
};

/// Speed limits of one role, m/s, by what it is doing (paper IV gives the order, the values are chosen).
struct RoleSpeeds {
  double travel = 0.6;   ///< going home, supporting, positioning
  double acquire = 0.5;  ///< lining up behind the ball
  double dribble = 0.5;  ///< pushing the ball (ball in the scoop)
};

/// Paper IV: "the goalie moves the fastest", "the halfback moves slightly slower while acquiring ...
/// but will speed up once the ball is in its scoop", "the forward moves the slowest during ball
/// acquisition and dribbling". The floater uses the speeds of the sub-role it is playing (chosen).
struct SpeedParams {
  RoleSpeeds goalie{0.91, 0.91, 0.91};
  RoleSpeeds halfback{0.75, 0.55, 0.80};
  RoleSpeeds forward{0.60, 0.40, 0.40};
  double neutral = 0.30;  ///< a robot without a role (chosen: slow and harmless)
};

/// Motor-schema gains and radii (chosen; in the spirit of Clay's defaults).
struct SchemaParams {
  double ball_behind_distance = 0.35;  ///< m behind the ball of the line-up point
  double align_angle = 0.45;           ///< rad: within this cone behind the ball the robot drives through it
  double ball_swirl_safety = 0.25;     ///< m: swirl around the ball at full strength inside this
  double ball_swirl_influence = 0.7;   ///< m: no swirl around the ball beyond this
  double ball_swirl_gain = 1.0;
  double teammate_safety = 0.6;        ///< m: full repulsion inside this (two robot radii and a gap)
  double influence_nonessential = 1.5; ///< m: sphere of influence of teammates in non-essential behaviours
  double influence_essential = 1.0;    ///< m: ... in essential behaviours (paper VI.A: avoidance minimised)
  double avoid_gain_nonessential = 1.5;///< weight of teammate repulsion in non-essential behaviours (paper VI.A: increased)
  double avoid_gain_essential = 0.5;   ///< weight of teammate swirl in essential behaviours (paper VI.A: minimised)
  double goal_gain = 1.0;              ///< weight of the move-to schema towards the current goal point
  double arrive_radius = 0.5;          ///< m: linear attraction slows down inside this
  double home_tolerance = 0.25;        ///< m: at the homebase
  double noise_gain = 0.1;             ///< weight of the noise schema (breaks symmetric deadlocks)
  TimeUs noise_period_us = 500'000;    ///< how long one noise direction is held
};

/// Coordination (paper V, VI).
struct CoordinationParams {
  double claim_distance = 1.0;            ///< m: a player may claim the ball within this (paper VI.B)
  TimeUs claim_timeout_us = 1'000'000;    ///< a have-ball claim not refreshed for this long lapses (chosen)
  TimeUs claim_refresh_us = 250'000;      ///< a claim is re-sent this often (chosen)
  TimeUs position_period_us = 100'000;    ///< position messages are sent this often (chosen, 10 Hz)
  TimeUs teammate_timeout_us = 1'000'000; ///< a teammate not heard for this long is forgotten (chosen)
  TimeUs search_timeout_us = 4'000'000;   ///< searching this long sends a player home (paper IV; value chosen)
  TimeUs ball_memory_us = 1'000'000;      ///< a remembered ball older than this is unknown (chosen)
  double support_behind = 1.0;            ///< m behind the ball holder of the support point (paper VI.C; value chosen)
  double support_side = 1.0;              ///< m to the side of the ball holder (paper VI.C; value chosen)
};

/// Goalie support by the halfback (paper VI.C, Fig. 4).
struct GoalieSupportParams {
  double entry_depth = 0.35;        ///< m in front of the goal line of the entry point (chosen)
  double entry_lateral = 0.9;       ///< m from the long axis of the entry point, on the side opposite the goalie (chosen)
  double guard_offset = 0.35;       ///< m in front of the penalty box of the guard point (paper "just in front"; value chosen)
  double arrive_tolerance = 0.2;    ///< m (chosen)
  TimeUs box_time_limit_us = 10'000'000;  ///< a second defender may stay this long in the box (rules 2001, paper VI.C)
  TimeUs box_time_budget_us = 7'000'000;  ///< the halfback leaves the box after this long whatever happens (chosen, under the limit)
  double box_hysteresis = 0.05;     ///< m: the goalie's box crossing must pass the line by this much (chosen)
};

/// Which dynamic role assignment policy a controller runs (paper VII.B and two more).
enum class PolicyKind : std::uint8_t {
  none = 0,        ///< never proposes
  case_based = 1,  ///< the paper's trigger (VII.B)
  utility = 2,     ///< CS Freiburg / ART style utilities with hysteresis (paper II)
  cost = 3,        ///< minimum total distance to role positions (Hungarian algorithm)
};

struct PolicyParams {
  PolicyKind kind = PolicyKind::case_based;
  TimeUs proposal_cooldown_us = 2'000'000;  ///< no new proposal this soon after the last (chosen)
  TimeUs lost_control_window_us = 500'000;  ///< the halfback's loss of the ball counts this long (chosen)
  /// Where the case-based trigger starts, as a share of their half measured from the centre line:
  /// 0.5 = "the upper half of the offensive zone" (the paper, VII.B); 0 = the whole offensive zone.
  double case_trigger_from = 0.5;
  double utility_hysteresis = 0.75;         ///< m-equivalent bonus of the current holder of a role (chosen)
  TimeUs utility_dwell_us = 500'000;        ///< a better assignment must persist this long (chosen)
  double cost_margin = 1.0;                 ///< m: the optimal assignment must save at least this much (chosen)
};

/// The collaboration of sections V and VI, one switch each, so that experiments can turn it off (all
/// on is the 2001 team; all off with PolicyKind::none is the 2000-style team of paper VI.C).
struct Features {
  bool teammate_avoidance = true;     ///< V.A, VI.A: avoid teammates at all (off: drive through them)
  bool hierarchical_avoidance = true; ///< VI.A: avoid by rank (off: every robot avoids every teammate)
  bool ball_claiming = true;          ///< VI.B: have-ball claims (off: never claim, ignore teammates' claims)
  bool goalie_support = true;         ///< VI.C, Fig. 4: the halfback covers the goal when the goalie leaves
  bool offensive_support = true;      ///< VI.C: the player without the ball supports the one with it
};

/// Everything a controller is configured with.
struct BehaviourParams {
  std::uint8_t team_size = 4;  ///< robots on the team, 4..16 (the middle-size league has 4)
  FieldParams field{};
  DriveParams drive{};
  SpeedParams speeds{};
  SchemaParams schema{};
  CoordinationParams coordination{};
  GoalieSupportParams goalie_support{};
  PolicyParams policy{};
  Features features{};
};

/// Why a parameter set is unusable, or nullptr when it is fine.
const char* check_params(const BehaviourParams& p);

}  // namespace roleswap::behaviours
