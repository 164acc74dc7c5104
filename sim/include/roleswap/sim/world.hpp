// The physical world: field, walls, goals, ball and Cye robots with trailers, on ODE 0.16 (double
// precision). Headless, single-threaded and bit-identical for identical inputs. Only the physics
// lives here; sensing, control, refereeing and statistics are layered on top (match.hpp).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "roleswap/sim/params.hpp"

namespace roleswap::sim {

/// A planar pose in the world frame.
struct Pose2 {
  double x = 0, y = 0, theta = 0;
};

enum class TeamSide : std::uint8_t { home = 0, away = 1 };
inline const char* to_string(TeamSide s) { return s == TeamSide::home ? "home" : "away"; }

/// How broad-phase collision is done. docs/sim.md has the measured costs.
enum class SpaceKind : std::uint8_t { simple, hash, sweep_and_prune };

/// How wheels are modelled. `contact` (default): a driven wheel is a contact point under the drive
/// unit whose contact motion is the wheel's surface speed. `bodies`: the straightforward model,
/// each wheel a body on a hinge (velocity motor for driven wheels), kept for comparison.
enum class WheelModel : std::uint8_t { contact, bodies };

struct WorldConfig {
  FieldParams field;
  BallParams ball;
  RobotParams robot;
  PhysicsParams physics;
  int robots_per_team = 4;
  SpaceKind space = SpaceKind::sweep_and_prune;
  WheelModel wheels = WheelModel::contact;
  bool profile = false;  ///< time the phases of each step into WorldStats (benchmark only)
};

/// What the physics can tell about one robot.
struct RobotState {
  Pose2 pose;                  ///< drive unit: centre of the wheel axle, heading
  Pose2 trailer;               ///< trailer: hitch point is pose.x/y, heading of the trailer
  double hitch_angle = 0;      ///< rad, trailer heading minus drive heading, in (-pi, pi]
  double speed = 0;            ///< m/s along the heading
  double yaw_rate = 0;         ///< rad/s
  double wheel_left = 0;       ///< m/s: surface speed the motors actually turn at (after the ramp)
  double wheel_right = 0;
  double up_z = 1;             ///< z component of the drive unit's up axis (1 upright, <0 upside down)
  double z = 0;                ///< height of the drive unit's origin
};

struct BallState {
  double x = 0, y = 0, z = 0;
  double vx = 0, vy = 0, vz = 0;
};

/// Physics integrity detectors. Each counts rising edges (an event, not every step it lasts).
struct IntegrityCounters {
  std::uint64_t nan = 0;             ///< a non-finite position or velocity (world reset follows)
  std::uint64_t flipped = 0;         ///< a drive unit tilted past 60 degrees
  std::uint64_t ball_out = 0;        ///< the ball outside the walls (tunnelled) or below the ground
  std::uint64_t hitch_past_stop = 0; ///< a hitch beyond its stop plus tolerance
  std::uint64_t total() const { return nan + flipped + ball_out + hitch_past_stop; }
  friend bool operator==(const IntegrityCounters&, const IntegrityCounters&) = default;
};

/// Cost figures of the last steps, for the benchmark and docs (not part of the physics).
struct WorldStats {
  std::uint64_t steps = 0;
  std::uint64_t contacts = 0;        ///< contact joints created, summed over steps
  std::uint64_t narrow_tests = 0;    ///< geom pairs handed to dCollide, summed over steps
  double max_hitch_gap = 0;          ///< m: worst separation of a hitch's two anchor points (solver error)
  double max_penetration = 0;        ///< m: deepest contact seen (solver and step-size error)
  // With WorldConfig::profile, wall time spent per phase, summed over steps (nanoseconds).
  std::uint64_t collide_ns = 0;      ///< broad and narrow phase (dSpaceCollide)
  std::uint64_t ground_ns = 0;       ///< wheel, ball and tipped-box ground contacts
  std::uint64_t solve_ns = 0;        ///< dWorldQuickStep and emptying the contact group
  std::uint64_t check_ns = 0;        ///< integrity detectors
};

class World {
 public:
  explicit World(const WorldConfig& config);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const WorldConfig& config() const { return config_; }
  int robot_count() const { return 2 * config_.robots_per_team; }
  static TeamSide team_of(int robot, int robots_per_team) {
    return robot < robots_per_team ? TeamSide::home : TeamSide::away;
  }

  /// Puts a robot at a pose, at rest, upright, its trailer straight behind it.
  void place_robot(int robot, Pose2 pose);
  /// Puts the ball on the ground at (x, y) with a velocity (rolling, if horizontal).
  void place_ball(double x, double y, double vx = 0, double vy = 0, double vz = 0);
  /// Wheel surface speeds in m/s; clamped to +-max_wheel_speed, reached through the motor ramp.
  void set_wheel_command(int robot, double left, double right);
  /// Stops a robot dead (motors and body), used by the referee when it lifts a robot.
  void freeze_robot(int robot);

  /// One fixed physics step (dWorldQuickStep), then the integrity detectors.
  void step();

  std::uint64_t steps() const { return stats_.steps; }
  double time() const;
  TimeUs time_us() const;

  RobotState robot(int robot) const;
  BallState ball() const;
  /// True if the ball's centre is in the scoop of this robot (ball-in-scoop sensor).
  bool ball_in_scoop(int robot, double margin) const;
  /// True if robots a and b had a contact joint between them in the last step.
  bool pair_contact(int a, int b) const;

  /// True if the drive unit or its scoop touched a wall or another robot in the last step (the
  /// Cye's bump sensing).
  bool bumped(int robot) const;

  /// A stable hash of every body's position, orientation and velocities and the motor states.
  std::uint64_t state_hash() const;

  const IntegrityCounters& integrity() const { return integrity_; }
  const WorldStats& stats() const { return stats_; }
  /// Set when the last step found the ball out of the field; the referee must re-place it.
  bool ball_out_now() const { return ball_out_now_; }
  /// Robots found flipped (rising edge) in the last step; the referee rights them.
  const std::vector<int>& flipped_now() const { return flipped_now_; }
  /// Set when the last step found a NaN; the world has already been reset to rest.
  bool nan_now() const { return nan_now_; }

  struct Impl;

 private:
  void check_integrity();

  WorldConfig config_;
  std::unique_ptr<Impl> impl_;
  IntegrityCounters integrity_;
  WorldStats stats_;
  bool ball_out_now_ = false;
  bool ball_was_out_ = false;
  bool nan_now_ = false;
  std::vector<int> flipped_now_;
};

/// Wraps an angle into (-pi, pi].
double wrap_angle(double a);

}  // namespace roleswap::sim
