// Physics of one robot and the ball: differential drive kinematics, the trailer and its stops,
// the ball against the walls at 20 m/s.
#include <gtest/gtest.h>

#include <cmath>

#include "roleswap/sim/world.hpp"

namespace roleswap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

WorldConfig one_robot_config() {
  WorldConfig c;
  c.robots_per_team = 1;
  return c;
}

// A world with robot 0 at the centre heading +x and robot 1 parked out of the way.
struct OneRobot {
  World world{one_robot_config()};
  OneRobot() {
    world.place_robot(0, {0, 0, 0});
    world.place_robot(1, {3.5, 2.0, 0});
    world.place_ball(-3.5, -2.0);
  }
  void run(double seconds) {
    const auto steps = static_cast<int>(std::lround(seconds / world.config().physics.step));
    for (int i = 0; i < steps; ++i) world.step();
  }
};

TEST(DifferentialDrive, DrivesStraightAtTheCommandedSpeed) {
  OneRobot r;
  r.world.set_wheel_command(0, 0.5, 0.5);
  r.run(4.0);
  const RobotState s = r.world.robot(0);
  // The motors ramp at max_wheel_accel: 0.25 s to reach 0.5 m/s, covering half the distance.
  const double ramp = 0.5 / r.world.config().robot.max_wheel_accel;
  const double expected = 0.5 * 4.0 - 0.5 * ramp / 2;
  EXPECT_NEAR(s.pose.x, expected, 0.03 * expected);
  EXPECT_NEAR(s.pose.y, 0.0, 0.01);
  EXPECT_NEAR(s.pose.theta, 0.0, 0.01);
  EXPECT_NEAR(s.speed, 0.5, 0.01);
  EXPECT_NEAR(s.hitch_angle, 0.0, 0.02);
  EXPECT_EQ(r.world.integrity().total(), 0u);
}

TEST(DifferentialDrive, TopSpeedIsClamped) {
  OneRobot r;
  r.world.set_wheel_command(0, 5.0, 5.0);
  r.run(1.5);
  EXPECT_NEAR(r.world.robot(0).speed, r.world.config().robot.max_wheel_speed, 0.02);
}

// Curvature must follow kappa = (vr - vl) / (track * v) across a range of wheel speed differences.
TEST(DifferentialDrive, CurvatureFollowsWheelSpeedDifference) {
  const double track = RobotParams{}.wheel_track;
  for (double diff : {0.05, 0.1, 0.2, 0.3}) {
    OneRobot r;
    const double v = 0.4;
    r.world.set_wheel_command(0, v - diff / 2, v + diff / 2);
    r.run(1.5);  // past the ramp, trailer settled into the turn
    const RobotState s = r.world.robot(0);
    const double kappa = s.yaw_rate / s.speed;
    const double expected = diff / (track * v);
    EXPECT_NEAR(kappa, expected, 0.06 * expected) << "wheel speed difference " << diff;
    EXPECT_NEAR(s.speed, v, 0.02 * v) << "wheel speed difference " << diff;
  }
}

TEST(DifferentialDrive, TurnsInPlace) {
  OneRobot r;
  r.world.set_wheel_command(0, -0.2, 0.2);
  r.run(0.6);
  const RobotState s = r.world.robot(0);
  EXPECT_NEAR(s.yaw_rate, 0.4 / RobotParams{}.wheel_track, 0.08);
  EXPECT_NEAR(s.pose.x, 0.0, 0.02);
  EXPECT_NEAR(s.pose.y, 0.0, 0.02);
}

// The straightforward model (wheel bodies on motorised hinges), kept for comparison, must also be a
// differential drive; it is less exact (QuickStep lets the hinges give a little).
TEST(DifferentialDrive, WheelBodiesModelAlsoDrivesAndTurns) {
  WorldConfig c = one_robot_config();
  c.wheels = WheelModel::bodies;
  World w(c);
  w.place_robot(0, {0, 0, 0});
  w.place_robot(1, {3.5, 2.0, 0});
  w.place_ball(-3.5, -2.0);
  w.set_wheel_command(0, 0.5, 0.5);
  for (int i = 0; i < 2000; ++i) w.step();
  RobotState s = w.robot(0);
  EXPECT_NEAR(s.speed, 0.5, 0.02);
  EXPECT_NEAR(s.wheel_left, 0.5, 0.02);  // encoder from the hinge rate
  EXPECT_GT(s.pose.x, 0.85);
  w.set_wheel_command(0, 0.3, 0.5);
  for (int i = 0; i < 1500; ++i) w.step();
  s = w.robot(0);
  const double expected = 0.2 / (c.robot.wheel_track * 0.4);
  EXPECT_NEAR(s.yaw_rate / s.speed, expected, 0.05 * expected);
  EXPECT_EQ(w.integrity().total(), 0u);
}

TEST(Trailer, FollowsThroughATurnAndStraightensAgain) {
  OneRobot r;
  r.world.place_robot(0, {-2.0, -1.0, 0});
  r.world.set_wheel_command(0, 0.6, 0.6);
  r.run(1.0);
  r.world.set_wheel_command(0, 0.3, 0.6);  // left turn
  double max_hitch = 0;
  for (int i = 0; i < 3000; ++i) {
    r.world.step();
    max_hitch = std::max(max_hitch, std::abs(r.world.robot(0).hitch_angle));
  }
  const RobotState turning = r.world.robot(0);
  EXPECT_GT(max_hitch, 0.1);  // the trailer lags in a turn ...
  EXPECT_LT(turning.hitch_angle, 0.0);  // ... on the outside: its heading is behind the drive's
  r.world.set_wheel_command(0, 0.6, 0.6);
  r.run(3.0);
  const RobotState s = r.world.robot(0);
  EXPECT_NEAR(s.hitch_angle, 0.0, 0.05);  // and straightens out behind it
  EXPECT_EQ(r.world.integrity().total(), 0u);
}

TEST(Trailer, SpinningInPlaceStopsAtTheHitchLimitsAndDragsTheTrailer) {
  OneRobot r;
  const double stop = RobotParams{}.hitch_stop;
  r.world.set_wheel_command(0, -0.5, 0.5);
  double max_hitch = 0, drive_turned = 0, last = 0;
  for (int i = 0; i < 6000; ++i) {
    r.world.step();
    const RobotState s = r.world.robot(0);
    max_hitch = std::max(max_hitch, std::abs(s.hitch_angle));
    drive_turned += wrap_angle(s.pose.theta - last);
    last = s.pose.theta;
  }
  EXPECT_GT(max_hitch, stop - 0.05);  // reached the stop
  EXPECT_LT(max_hitch, stop + RobotParams{}.hitch_stop_tolerance);
  EXPECT_GT(drive_turned, 2 * kPi);  // kept turning, dragging the trailer round
  EXPECT_EQ(r.world.integrity().hitch_past_stop, 0u);
  EXPECT_EQ(r.world.integrity().flipped, 0u);
}

TEST(Trailer, NoTrailerOption) {
  WorldConfig c = one_robot_config();
  c.robot.with_trailer = false;
  World w(c);
  w.place_robot(0, {0, 0, 0});
  w.set_wheel_command(0, 0.5, 0.5);
  for (int i = 0; i < 2000; ++i) w.step();
  EXPECT_NEAR(w.robot(0).pose.y, 0.0, 0.01);
  EXPECT_GT(w.robot(0).pose.x, 0.8);
  EXPECT_EQ(w.integrity().total(), 0u);
}

struct Shot {
  const char* what;
  double x, y, vx, vy;
};

// 20 m/s is far beyond anything a Cye can kick; the ball must still stay inside the walls.
TEST(Ball, ShotAtTheWallsAt20MetresPerSecondNeverTunnels) {
  const FieldParams f;
  const double v = 20.0;
  const Shot shots[] = {
      {"side wall, square", 0, 0, 0, v},
      {"side wall, other side", 1, 0, 0, -v},
      {"end wall beside the goal", 2, 1.8, v, 0},
      {"goal back wall", 2, 0, v, 0},
      {"own goal back wall", -2, 0.3, -v, 0},
      {"goal post corner", 2, 1.0, v, 0},
      {"corner, diagonal", 2.5, 0.5, v * std::cos(0.45), v * std::sin(0.45)},
      {"grazing the side wall", -3, 1.5, v * std::cos(0.15), v * std::sin(0.15)},
      {"into the goal at an angle", 2.5, -1.2, v * std::cos(0.3), v * std::sin(0.3)},
  };
  for (const Shot& s : shots) {
    WorldConfig c = one_robot_config();
    World w(c);
    w.place_robot(0, {-4.0, -2.2, 0});
    w.place_robot(1, {-4.0, 2.2, 0});
    w.place_ball(s.x, s.y, s.vx, s.vy);
    double max_abs_x = 0, max_abs_y = 0;
    bool reversed = false;
    for (int i = 0; i < 3000; ++i) {
      w.step();
      const BallState b = w.ball();
      max_abs_x = std::max(max_abs_x, std::abs(b.x));
      max_abs_y = std::max(max_abs_y, std::abs(b.y));
      if (b.vx * s.vx + b.vy * s.vy < 0) reversed = true;
    }
    EXPECT_EQ(w.integrity().ball_out, 0u) << s.what;
    EXPECT_EQ(w.integrity().nan, 0u) << s.what;
    EXPECT_LE(max_abs_y, f.half_width()) << s.what;
    EXPECT_LE(max_abs_x, f.half_length() + f.goal_depth) << s.what;
    EXPECT_TRUE(reversed) << s.what << ": the ball should bounce back";
  }
}

TEST(Ball, RollsToAStopThroughRollingFriction) {
  OneRobot r;
  r.world.place_ball(-2, 0.5, 1.0, 0);
  r.run(0.5);
  const double v_early = r.world.ball().vx;
  EXPECT_GT(v_early, 0.5);
  EXPECT_LT(v_early, 1.0);
  r.run(8.0);
  const BallState b = r.world.ball();
  EXPECT_LT(std::hypot(b.vx, b.vy), 0.05);
  EXPECT_GT(b.x, -2 + 0.5);  // rolled a fair way ...
  EXPECT_LT(b.x, -2 + 4.0);  // ... but not for ever
  EXPECT_NEAR(b.z, BallParams{}.radius, 0.005);
}

TEST(Ball, RobotPushesTheBallInItsScoop) {
  OneRobot r;
  r.world.place_ball(0.23, 0, 0, 0);
  EXPECT_TRUE(r.world.ball_in_scoop(0, 0.05));
  r.world.set_wheel_command(0, 0.5, 0.5);
  r.run(2.0);
  EXPECT_GT(r.world.ball().x, 0.8);
  EXPECT_TRUE(r.world.ball_in_scoop(0, 0.05));
  EXPECT_EQ(r.world.integrity().total(), 0u);
}

TEST(World, IdenticalInputsGiveIdenticalStates) {
  World a(one_robot_config()), b(one_robot_config());
  for (World* w : {&a, &b}) {
    w->place_robot(0, {0, 0, 0.3});
    w->place_ball(0.5, 0.2, 1.0, 0.1);
  }
  // Interleaved stepping: each world keeps its own copy of ODE's global random seed.
  for (int i = 0; i < 3000; ++i) {
    a.set_wheel_command(0, 0.4, 0.6);
    b.set_wheel_command(0, 0.4, 0.6);
    a.step();
    b.step();
  }
  EXPECT_EQ(a.state_hash(), b.state_hash());
}

TEST(World, RejectsBadConfiguration) {
  WorldConfig c;
  c.robots_per_team = 0;
  EXPECT_THROW(World{c}, std::invalid_argument);
  c = WorldConfig{};
  c.physics.step = 0;
  EXPECT_THROW(World{c}, std::invalid_argument);
  c = WorldConfig{};
  c.physics.quickstep_iterations = 0;
  EXPECT_THROW(World{c}, std::invalid_argument);
}

TEST(World, NonFiniteWheelCommandsAreIgnored) {
  OneRobot r;
  r.world.set_wheel_command(0, std::nan(""), INFINITY);
  r.run(0.5);
  EXPECT_EQ(r.world.integrity().nan, 0u);
  EXPECT_NEAR(r.world.robot(0).pose.x, 0.0, 0.01);
}

}  // namespace
}  // namespace roleswap::sim
