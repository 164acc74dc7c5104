#include "roleswap/behaviours/schemas.hpp"

#include <cmath>

namespace roleswap::behaviours {

namespace {
constexpr double kTiny = 1e-9;
}

Vec2 move_to(const Vec2& goal) {
  const double d = goal.norm();
  if (d < kTiny) return Vec2::Zero();
  return goal / d;
}

Vec2 linear_attraction(const Vec2& goal, double dead_zone, double controlled_zone) {
  const double d = goal.norm();
  if (d <= dead_zone || d < kTiny) return Vec2::Zero();
  const double m = d >= controlled_zone ? 1.0 : (d - dead_zone) / (controlled_zone - dead_zone);
  return goal / d * m;
}

double influence_profile(double d, double safety, double influence) {
  if (d <= safety) return 1.0;
  if (d >= influence) return 0.0;
  return (influence - d) / (influence - safety);
}

Vec2 linear_repulsion(const Vec2& obstacle, double safety, double influence) {
  const double d = obstacle.norm();
  const double m = influence_profile(d, safety, influence);
  if (m == 0.0) return Vec2::Zero();
  if (d < kTiny) return Vec2(-m, 0.0);
  return -obstacle / d * m;
}

int swirl_direction(const Vec2& obstacle, const Vec2& goal) {
  // The left perpendicular of the obstacle direction has dot product cross(obstacle, goal) with the goal.
  return cross(obstacle, goal) < 0.0 ? -1 : 1;
}

Vec2 swirl(const Vec2& obstacle, const Vec2& goal, double safety, double influence) {
  const double d = obstacle.norm();
  const double m = influence_profile(d, safety, influence);
  if (m == 0.0) return Vec2::Zero();
  const Vec2 dir = d < kTiny ? Vec2(1.0, 0.0) : Vec2(obstacle / d);
  return left_perpendicular(dir) * (m * swirl_direction(obstacle, goal));
}

Vec2 NoiseSchema::sample(TimeUs now) {
  if (!started_ || now >= next_change_ || now < next_change_ - period_us_) {  // also re-draws if time went back
    started_ = true;
    const double angle = rng_.unit() * 2.0 * kPi;
    current_ = Vec2(std::cos(angle), std::sin(angle));
    next_change_ = now + period_us_;
  }
  return current_;
}

Vec2 superpose(std::span<const Weighted> terms) {
  Vec2 sum = Vec2::Zero();
  for (const Weighted& t : terms) sum += t.weight * t.vector;
  return sum;
}

Vec2 clamp_norm(const Vec2& v, double max_norm) {
  const double n = v.norm();
  if (n <= max_norm || n < kTiny) return v;
  return v * (max_norm / n);
}

}  // namespace roleswap::behaviours
