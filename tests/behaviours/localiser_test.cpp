// The localiser: goal sightings keep the estimate on the field when odometry slips or is kidnapped.
#include "roleswap/behaviours/localiser.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace roleswap::behaviours {
namespace {

const Vec2 kOwnGoal(-4.5, 0.0), kTheirGoal(4.5, 0.0);

// What a robot at `truth` sees of the goals: range and bearing, within a 100-degree camera.
std::vector<LandmarkSighting> sightings(const Pose& truth) {
  std::vector<LandmarkSighting> out;
  for (const Vec2& g : {kOwnGoal, kTheirGoal}) {
    const Vec2 d = g - truth.position;
    const double bearing = wrap_angle(std::atan2(d.y(), d.x()) - truth.heading);
    if (std::abs(bearing) <= 50.0 * kPi / 180.0) out.push_back({g, d.norm(), bearing});
  }
  return out;
}

double error(const Pose& a, const Pose& b) { return (a.position - b.position).norm(); }

TEST(Localiser, FollowsExactOdometry) {
  Localiser loc(7);
  Pose truth{Vec2(-2.0, 1.0), 0.2};
  loc.reset(truth, truth);
  for (int k = 0; k < 200; ++k) {
    truth.position += 0.02 * Vec2(std::cos(truth.heading), std::sin(truth.heading));
    truth.heading = wrap_angle(truth.heading - 0.005);
    loc.update(truth, sightings(truth));
  }
  EXPECT_LT(error(loc.pose(), truth), 0.15);
  EXPECT_LT(std::abs(wrap_angle(loc.pose().heading - truth.heading)), 0.1);
  EXPECT_GT(loc.stats().sightings_used, 100u);
}

TEST(Localiser, SightingsCorrectOdometryThatRunsOnWhileStuck) {
  // A robot pinned against an opponent, facing their goal: its odometry says it drives on at
  // 0.4 m/s for 10 s; raw odometry ends 4 m off, the estimate within about a metre (with one goal
  // in view, only the range to it says the robot is not moving).
  Localiser loc(11);
  const Pose truth{Vec2(1.0, 0.0), 0.0};
  Pose odometry = truth;
  loc.reset(truth, odometry);
  for (int k = 0; k < 200; ++k) {
    odometry.position.x() += 0.02;
    loc.update(odometry, sightings(truth));
  }
  EXPECT_GT(error(odometry, truth), 3.9);
  EXPECT_LT(error(loc.pose(), truth), 1.2);
}

TEST(Localiser, RecoversFromAKidnap) {
  // Told it is at one place while it really stands elsewhere, turning in place so that it sees
  // both goals in turn: sensor resetting brings it back.
  Localiser loc(3);
  Pose truth{Vec2(-1.0, -1.5), 0.0};
  const Pose wrong{Vec2(2.5, 1.5), 0.0};
  loc.reset(wrong, truth);
  for (int k = 0; k < 600; ++k) {
    truth.heading = wrap_angle(truth.heading + 0.03);
    loc.update(truth, sightings(truth));
  }
  EXPECT_LT(error(loc.pose(), truth), 0.6);
  EXPECT_GT(loc.stats().resets, 0u);
}

TEST(Localiser, RefusesNonFiniteInputAndKeepsItsEstimate) {
  Localiser loc(5);
  const Pose truth{Vec2(0.5, 0.5), 1.0};
  loc.reset(truth, truth);
  const Pose before = loc.pose();
  loc.update(Pose{Vec2(std::nan(""), 0.0), 0.0}, {});
  const std::vector<LandmarkSighting> bad{{kTheirGoal, std::nan(""), 0.0}, {kTheirGoal, -1.0, 0.0}};
  loc.update(truth, bad);
  EXPECT_EQ(loc.stats().sightings_refused, 3u);
  EXPECT_LT(error(loc.pose(), before), 0.05);
  EXPECT_TRUE(std::isfinite(loc.pose().heading));
}

TEST(Localiser, SameSeedSameEstimates) {
  Localiser a(42), b(42);
  Pose truth{Vec2(-3.0, 0.5), 0.3};
  a.reset(truth, truth);
  b.reset(truth, truth);
  for (int k = 0; k < 100; ++k) {
    truth.position += 0.01 * Vec2(std::cos(truth.heading), std::sin(truth.heading));
    const auto s = sightings(truth);
    a.update(truth, s);
    b.update(truth, s);
  }
  EXPECT_EQ(a.pose().position, b.pose().position);
  EXPECT_EQ(a.pose().heading, b.pose().heading);
}

TEST(Localiser, EstimatesStayInsideTheField) {
  Localiser loc(9);
  Pose odometry{Vec2(4.0, 2.0), 0.5};
  loc.reset(odometry, odometry);
  for (int k = 0; k < 100; ++k) {
    odometry.position += Vec2(0.1, 0.1);
    loc.update(odometry, {});
  }
  EXPECT_LE(loc.pose().position.x(), 4.9);
  EXPECT_LE(loc.pose().position.y(), 2.5);
}

}  // namespace
}  // namespace roleswap::behaviours
