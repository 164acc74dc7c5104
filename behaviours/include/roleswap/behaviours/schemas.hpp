// Motor schemas in the style of Clay (TeamBots): each maps egocentric positions to a desired
// velocity vector (magnitude 0..1, a fraction of the active speed limit); assemblages combine them
// by weighted linear superposition. Robot at the origin, x ahead, y to the left.
#pragma once

#include <cstddef>
#include <span>

#include "roleswap/behaviours/geometry.hpp"
#include "roleswap/fixed_vector.hpp"
#include "roleswap/rng.hpp"
#include "roleswap/types.hpp"

namespace roleswap::behaviours {

/// Unit vector towards `goal` (zero when already there).
Vec2 move_to(const Vec2& goal);

/// Towards `goal` with magnitude 0 inside `dead_zone`, rising linearly to 1 at `controlled_zone`
/// and 1 beyond (Clay's v_LinearAttraction_v). Requires dead_zone < controlled_zone.
Vec2 linear_attraction(const Vec2& goal, double dead_zone, double controlled_zone);

/// Strength of a repulsive or swirling schema at distance d: 1 inside `safety`, falling linearly to
/// 0 at `influence` (the sphere of influence), 0 beyond. Requires safety < influence.
double influence_profile(double d, double safety, double influence);

/// Away from `obstacle` with influence_profile strength (Clay's v_LinearRepulsion_v). An obstacle
/// exactly at the origin pushes straight back.
Vec2 linear_repulsion(const Vec2& obstacle, double safety, double influence);

/// Around `obstacle`, perpendicular to its direction, on the side that leads towards `goal`
/// (Clay's v_Swirl_vv), with influence_profile strength. When the goal lies straight through or
/// straight away from the obstacle the swirl goes left (counter-clockwise), so it never dithers.
Vec2 swirl(const Vec2& obstacle, const Vec2& goal, double safety, double influence);

/// Which way a swirl turns: +1 left (counter-clockwise), -1 right.
int swirl_direction(const Vec2& obstacle, const Vec2& goal);

/// Random unit vectors, each held for `period_us` (Clay's v_Noise_), from an explicit seeded
/// generator so that a run replays exactly.
class NoiseSchema {
 public:
  NoiseSchema(std::uint64_t seed, TimeUs period_us) : rng_(seed), period_us_(period_us) {}
  Vec2 sample(TimeUs now);

 private:
  SplitMix64 rng_;
  TimeUs period_us_;
  TimeUs next_change_ = 0;
  bool started_ = false;
  Vec2 current_ = Vec2::Zero();
};

/// One term of a superposition.
struct Weighted {
  Vec2 vector = Vec2::Zero();
  double weight = 0.0;
};

/// Weighted linear superposition: sum of weight * vector.
Vec2 superpose(std::span<const Weighted> terms);

/// v scaled down to magnitude `max_norm` if it is longer.
Vec2 clamp_norm(const Vec2& v, double max_norm);

/// A behavioural assemblage being built: up to kCapacity weighted schema outputs, no allocation.
class Assemblage {
 public:
  static constexpr std::size_t kCapacity = 24;
  /// Adds a term; returns false (and drops it) when full.
  bool add(const Vec2& v, double weight) { return terms_.push_back({v, weight}); }
  Vec2 sum() const { return superpose(std::span<const Weighted>(terms_.begin(), terms_.size())); }
  std::size_t size() const { return terms_.size(); }
  void clear() { terms_.clear(); }

 private:
  FixedVector<Weighted, kCapacity> terms_;
};

}  // namespace roleswap::behaviours
