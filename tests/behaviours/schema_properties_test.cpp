// Property tests of the schema arithmetic.
#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <vector>

#include "roleswap/behaviours/drive.hpp"
#include "roleswap/behaviours/schemas.hpp"

using namespace roleswap::behaviours;

namespace {
// Coordinates in [-5, 5] m with millimetre resolution.
rc::Gen<double> coord() {
  return rc::gen::map(rc::gen::inRange(-5000, 5001), [](int v) { return v / 1000.0; });
}
rc::Gen<Vec2> vec() {
  return rc::gen::apply([](double x, double y) { return Vec2(x, y); }, coord(), coord());
}
rc::Gen<double> positive(int lo_mm, int hi_mm) {
  return rc::gen::map(rc::gen::inRange(lo_mm, hi_mm), [](int v) { return v / 1000.0; });
}
}  // namespace

RC_GTEST_PROP(SchemaProperties, SuperpositionIsLinear, ()) {
  const auto n = *rc::gen::inRange<std::size_t>(0, 8);
  std::vector<Weighted> a, b, ab;
  for (std::size_t i = 0; i < n; ++i) a.push_back({*vec(), *coord()});
  for (std::size_t i = 0; i < n; ++i) b.push_back({*vec(), *coord()});
  const double k = *coord();
  std::vector<Weighted> scaled;
  for (const auto& t : a) scaled.push_back({t.vector, k * t.weight});
  ab = a;
  ab.insert(ab.end(), b.begin(), b.end());
  RC_ASSERT((superpose(ab) - (superpose(a) + superpose(b))).norm() < 1e-9);
  RC_ASSERT((superpose(scaled) - k * superpose(a)).norm() < 1e-9);
}

RC_GTEST_PROP(SchemaProperties, RepulsionMagnitudeDecreasesWithDistance, ()) {
  const Vec2 dir = *vec();
  RC_PRE(dir.norm() > 1e-3);
  const double safety = *positive(0, 1000), influence = safety + *positive(1, 3000);
  const double d1 = *positive(0, 6000), d2 = d1 + *positive(0, 3000);
  const Vec2 u = dir.normalized();
  RC_ASSERT(linear_repulsion(u * d2, safety, influence).norm() <= linear_repulsion(u * d1, safety, influence).norm() + 1e-12);
}

RC_GTEST_PROP(SchemaProperties, RepulsionPointsAwayAndStaysWithinUnitMagnitude, ()) {
  const Vec2 o = *vec();
  RC_PRE(o.norm() > 1e-3);
  const Vec2 r = linear_repulsion(o, 0.5, 2.0);
  RC_ASSERT(r.norm() <= 1.0 + 1e-12);
  RC_ASSERT(r.dot(o) <= 1e-12);
}

RC_GTEST_PROP(SchemaProperties, SchemasAreZeroBeyondTheSphereOfInfluence, ()) {
  const Vec2 o = *vec(), g = *vec();
  const double safety = *positive(0, 1000), influence = safety + *positive(1, 2000);
  RC_PRE(o.norm() >= influence);
  RC_ASSERT(linear_repulsion(o, safety, influence) == Vec2::Zero());
  RC_ASSERT(swirl(o, g, safety, influence) == Vec2::Zero());
}

RC_GTEST_PROP(SchemaProperties, SwirlIsPerpendicularToTheObstacleAndLeadsTowardsTheGoal, ()) {
  const Vec2 o = *vec(), g = *vec();
  RC_PRE(o.norm() > 1e-3);
  const Vec2 s = swirl(o, g, 0.5, 6.0);
  RC_ASSERT(std::fabs(s.dot(o)) < 1e-9);
  RC_ASSERT(s.dot(g) >= -1e-9);  // never away from the goal
  RC_ASSERT(s.norm() <= 1.0 + 1e-12);
}

RC_GTEST_PROP(SchemaProperties, MoveToIsUnitAndAttractionNeverExceedsOne, ()) {
  const Vec2 g = *vec();
  RC_PRE(g.norm() > 1e-6);
  RC_ASSERT(std::fabs(move_to(g).norm() - 1.0) < 1e-9);
  const Vec2 a = linear_attraction(g, 0.1, 1.0);
  RC_ASSERT(a.norm() <= 1.0 + 1e-12);
  RC_ASSERT(a.dot(g) >= 0.0);
}

RC_GTEST_PROP(DriveProperties, WheelsRespectTheTopSpeedAndTheRoleLimit, ()) {
  const Vec2 d = *vec();
  const double limit = *positive(0, 2000);
  DriveParams p;
  const DriveCommand c = follow_vector(d, limit, p);
  RC_ASSERT(std::fabs(c.left) <= p.top_speed + 1e-9);
  RC_ASSERT(std::fabs(c.right) <= p.top_speed + 1e-9);
  RC_ASSERT(c.speed <= std::fmin(limit, p.top_speed) + 1e-9);
  RC_ASSERT(c.speed >= 0.0);
  RC_ASSERT(std::fabs((c.left + c.right) / 2 - c.speed) < 1e-9);
  RC_ASSERT(std::fabs((c.right - c.left) / p.wheel_base - c.turn_rate) < 1e-9);
}

RC_GTEST_PROP(DriveProperties, TurnsTowardsTheDesiredSide, ()) {
  const Vec2 d = *vec();
  RC_PRE(std::fabs(d.y()) > 1e-3 && d.norm() > 1e-3);
  const DriveCommand c = follow_vector(d, 0.5, DriveParams{});
  RC_ASSERT((c.turn_rate > 0.0) == (d.y() > 0.0));
}

RC_GTEST_PROP(DriveProperties, WheelCommandKeepsTheCurvatureWhenScaling, ()) {
  const double v = *positive(1, 3000), w = *coord();
  DriveParams p;
  const DriveCommand c = wheel_command(v, w, p);
  RC_ASSERT(std::fabs(c.left) <= p.top_speed + 1e-9 && std::fabs(c.right) <= p.top_speed + 1e-9);
  RC_ASSERT(std::fabs(c.turn_rate * v - w * c.speed) < 1e-9);  // w/v unchanged
}
