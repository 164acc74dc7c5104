// Every physical, sensing and refereeing parameter of the simulator, in one place, with units and
// sources. docs/sim.md explains the choices; change them here, nowhere else.
//
// Frames: the world frame has x along the field (the home team defends the goal at x = -length/2
// and attacks +x), y to the left, z up, origin at the centre spot. Angles in radians, CCW from +x.
#pragma once

#include <array>
#include <cstdint>

#include "roleswap/types.hpp"

namespace roleswap::sim {

/// The RoboCup middle-size field of 2000/2001 (the paper's period): about 9 m by 5 m inside walls.
struct FieldParams {
  double length = 9.0;             ///< m, goal line to goal line, inside the end walls
  double width = 5.0;              ///< m, side wall to side wall
  double wall_height = 0.5;        ///< m, MSL walls of the period were about 50 cm
  double wall_thickness = 0.25;    ///< m; thick walls are one of the guards against tunnelling
  double goal_width = 2.0;         ///< m, opening in the end wall
  double goal_depth = 0.4;         ///< m, pocket behind the goal line
  double penalty_area_depth = 1.0; ///< m from the goal line (the "defense area" of the 10 s rule)
  double penalty_area_width = 3.0; ///< m, centred on the goal
  double spot_from_goal = 2.0;     ///< m: penalty spots 2 m in front of each goal (paper, V-B)
  double spot_lateral = 1.5;       ///< m: the left/right spots of each row of three (assumed)

  double half_length() const { return length / 2; }
  double half_width() const { return width / 2; }
  /// The nine penalty spots: three on the centre line and three 2 m in front of each goal.
  std::array<std::array<double, 2>, 9> penalty_spots() const {
    std::array<std::array<double, 2>, 9> s{};
    const double xs[3] = {-(half_length() - spot_from_goal), 0.0, half_length() - spot_from_goal};
    const double ys[3] = {-spot_lateral, 0.0, spot_lateral};
    std::size_t k = 0;
    for (double x : xs)
      for (double y : ys) s[k++] = {x, y};
    return s;
  }
};

/// The ball: orange, FIFA size 5 (68-70 cm circumference, 410-450 g) as MSL used then.
struct BallParams {
  double radius = 0.11;            ///< m (circumference 0.69 m)
  double mass = 0.43;              ///< kg
  double inertia_factor = 2.0 / 3; ///< I = f m r^2; 2/3 is a thin shell (an inflated ball)
  double ground_mu = 0.5;          ///< sliding friction ball/carpet
  double rolling_resistance = 0.04;///< c_rr on carpet; ODE rolling friction rho = c_rr * radius
  double spin_resistance = 0.002;  ///< m: ODE rhoN, friction torque about the contact normal
  double wall_mu = 0.05;           ///< ball/wall friction: smooth painted walls (a spinning ball
                                   ///< would otherwise climb a wall it hits hard, docs/sim.md)
  double robot_mu = 0.3;           ///< ball/robot friction
  double wall_bounce = 0.6;        ///< restitution ball/wall
  double robot_bounce = 0.35;      ///< restitution ball/robot
  double ground_bounce = 0.3;      ///< restitution ball/ground (only matters if it is lifted)
  double bounce_threshold = 0.1;   ///< m/s: slower impacts do not bounce
  double linear_damping = 0.0;     ///< per-step ODE damping; rolling friction does the work
};

/// One Cye robot: the two-wheeled drive unit with its scoop, and the passive trailer on a hitch.
/// Sources: Cye (Probotics) data sheet figures quoted in issue 7 and the paper's section III;
/// masses and the scoop shape are estimates (docs/sim.md).
struct RobotParams {
  // Drive unit (a box; the two wheels are at its sides, the 0.41 m side is across the wheels).
  double drive_length = 0.23;      ///< m, along the heading
  double drive_width = 0.41;       ///< m, across the wheels
  double drive_height = 0.11;      ///< m
  double drive_mass = 4.5;         ///< kg (drive unit with batteries, estimate)
  double drive_clearance = 0.01;   ///< m between the ground and the bottom of the box
  double wheel_radius = 0.064;     ///< m
  double wheel_track = 0.36;       ///< m between the wheel contact points
  double max_wheel_speed = 0.91;   ///< m/s surface speed of a wheel (Cye top speed)
  double max_wheel_accel = 2.0;    ///< m/s^2, the motor's velocity ramp (estimate)
  double wheel_mu = 0.9;           ///< traction (rubber on carpet), both directions
  /// N per driven wheel (contact model): the motor's force limit, below the traction limit (about
  /// 0.9 x 25 N), so that a blocked Cye stalls instead of spinning its wheels, as the real one does
  /// (its bump sensing is stall detection) and its odometry does not run on while it is stuck.
  double wheel_max_force = 12.0;
  double wheel_mass = 0.3;         ///< kg, only for WheelModel::bodies
  double wheel_max_torque = 3.0;   ///< N m, only for WheelModel::bodies (above the traction limit)
  double caster_radius = 0.02;     ///< m, frictionless caster at the back of the drive unit
  double caster_offset = 0.09;     ///< m behind the wheel axle

  // Scoop: a shallow plate in front with two side lips; the ball rests in it when dribbled.
  double scoop_depth = 0.12;       ///< m it reaches in front of the drive unit
  double scoop_inner_width = 0.26; ///< m between the side lips (ball diameter 0.22 fits)
  double scoop_lip_thickness = 0.02; ///< m
  double scoop_lip_height = 0.05;  ///< m; low, so the ball's centre (0.11 m) is above it
  double scoop_back_height = 0.08; ///< m, the front face of the drive unit the ball rests on

  // Trailer, hitched at the drive unit's centre (the drive unit turns freely under it).
  double trailer_length = 0.45;    ///< m, hitch to rear end
  double trailer_width = 0.39;     ///< m
  double trailer_height = 0.10;    ///< m of the body that carries the laptop
  double trailer_axle = 0.33;      ///< m behind the hitch
  double trailer_mass = 3.0;       ///< kg (trailer, laptop, camera mast; estimate)
  double trailer_wheel_radius = 0.04; ///< m, two passive wheels
  double trailer_wheel_track = 0.33;  ///< m
  double trailer_wheel_lateral_mu = 0.9; ///< side grip of a passive wheel
  double trailer_rolling_mu = 0.0;    ///< rolling resistance of a passive wheel; 0 (free
                                      ///< rolling) drops a friction row per wheel
  double trailer_clearance = 0.13; ///< m: the trailer body rides above the drive unit
  double hitch_stop = 1.5707963267948966; ///< rad, +- stop of the hitch hinge
  double hitch_stop_tolerance = 0.0873;   ///< rad (5 degrees) overshoot before it counts
  bool with_trailer = true;
};

/// Camera and odometry (the paper's section III and its second limitation, section VIII).
struct SensorParams {
  double camera_fov = 1.7453292519943295; ///< rad (100 degrees), centred on the heading
  double camera_range = 3.0;       ///< m for the ball and robots
  double goal_range = 12.0;        ///< m: goals are large coloured objects, seen from anywhere
  double range_noise_rel = 0.05;   ///< sigma of range noise, fraction of the range
  double range_noise_abs = 0.02;   ///< m, plus this
  double bearing_noise = 0.035;    ///< rad sigma (2 degrees)
  double miss_probability = 0.05;  ///< chance an object in view is not reported this frame
  double scoop_depth_margin = 0.05;///< m: ball-in-scoop if its centre is this close to the scoop
  // Odometry: systematic drift from per-robot wheel radius and track errors drawn once per match,
  // plus white noise on each wheel's travel.
  double wheel_scale_error = 0.005; ///< max |relative error| of each wheel's assumed radius
  double track_scale_error = 0.01; ///< max |relative error| of the assumed wheel track
  double wheel_travel_noise = 0.01;///< m per sqrt(m): a wheel's travel noise (a random walk)
};

/// The physics engine settings (ODE 0.16, double precision, dWorldQuickStep only).
struct PhysicsParams {
  double step = 0.001;             ///< s, fixed (1 kHz)
  int quickstep_iterations = 10;  ///< converged: see docs/sim.md (fewer drags trailers wrongly)
  double quickstep_sor = 1.3;      ///< over-relaxation
  double erp = 0.2;
  double cfm = 1e-5;
  double contact_surface_layer = 0.0005; ///< m of allowed penetration (stops contact jitter)
  double contact_max_correcting_vel = 2.0; ///< m/s
  int max_contacts_per_pair = 4;   ///< box-box may report up to 8; 4 is enough on flat ground
  double gravity = 9.81;
};

/// Referee rules the team exploits (paper V-B, VI-C) and restarts.
struct RefereeParams {
  double no_progress_seconds = 10.0; ///< ball back to the nearest spot after this long ...
  double progress_distance = 0.5;    ///< ... without the ball leaving a circle of this radius
  double second_defender_limit = 10.0; ///< s a second defender may be in its penalty area
  double spot_clearance = 0.45;      ///< m: a spot is used only if no robot centre is closer
  double kickoff_pause = 0.0;        ///< s after a goal before play resumes (robots frozen)
};

/// How the report measures team play.
struct MetricParams {
  double possession_distance = 0.40; ///< m ball centre to drive-unit centre to "have" the ball
  double interference_gap = 0.10;    ///< m between drive-unit boxes counts as interference
  double guard_depth = 1.0;          ///< m: a robot this close to its goal line, within the
  double guard_half_width = 1.5;     ///< m  penalty area's width, guards the goal
};

}  // namespace roleswap::sim
