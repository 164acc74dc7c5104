// Pose estimation from odometry and landmark sightings: Monte Carlo localisation (a particle
// filter), as RoboCup teams localise. Odometry alone drifts without bound as soon as the wheels slip
// (a robot pushing against another, or turning against its trailer's hitch stops, reports motion it
// did not make), and the paper names bad localisation as the team's main weakness (VIII); the goals
// are landmarks every robot can see. With one landmark in view (the camera's 100 degrees rarely
// hold both goals) heading and position are not jointly observable at one instant; a particle
// cloud keeps every pose consistent with the history until motion makes it observable. (A
// linearised EKF and a gated complementary filter were tried first: both left the field after
// rotational slip.)
//
// Deterministic: every random draw comes from a SplitMix64 seeded by the host. Sensor-agnostic and
// I/O-free like the rest of behaviours/: the host feeds the raw odometry pose (any frame, used
// consistently) and range/bearing sightings of landmarks at known field positions.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "roleswap/behaviours/geometry.hpp"
#include "roleswap/rng.hpp"

namespace roleswap::behaviours {

/// A landmark at a known field position, seen at `range` metres and `bearing` radians.
struct LandmarkSighting {
  Vec2 landmark = Vec2::Zero();
  double range = 0.0;
  double bearing = 0.0;
};

struct LocaliserParams {
  double travel_noise = 0.10;     ///< translation sigma per metre the odometry reports
  double turn_noise = 0.35;       ///< rotation sigma per radian the odometry reports (turning drags the trailer: slip)
  double turn_shift_noise = 0.04; ///< position sigma (m) per radian turned (the trailer drags the unit sideways)
  double travel_turn_noise = 0.05;///< rotation sigma (rad) per metre travelled
  /// Slip: the share of the reported motion that really happened is drawn per particle and step
  /// from [slip_min, 1] with this probability (pushing matches and hitch stops make it small).
  double slip_probability = 0.15;
  double slip_min = 0.0;
  double range_sigma_rel = 0.07;  ///< sighting range sigma: share of the range...
  double range_sigma_abs = 0.04;  ///< ... plus this (m)
  double bearing_sigma = 0.05;    ///< sighting bearing sigma (rad)
  double outlier_weight = 0.02;   ///< likelihood floor (a false or occluded sighting)
  /// Sensor resetting: this share of the particles is redrawn from the poses that would see the
  /// landmark so (any heading), which recovers a robot that is lost...
  double reset_share = 0.10;
  double lost_likelihood = 0.02;  ///< ... when the cloud's expected likelihood of a sighting is below this
  std::uint32_t lost_after = 10;  ///< ... for this many sightings in a row
  double bound_x = 4.9, bound_y = 2.5;  ///< where a robot can physically be (field plus goal depth)
};

/// Counters for reports and tests.
struct LocaliserStats {
  std::uint64_t sightings_used = 0;
  std::uint64_t sightings_refused = 0;  ///< not finite
  std::uint64_t resamples = 0;
  std::uint64_t resets = 0;  ///< sightings that triggered sensor resetting
};

class Localiser {
 public:
  static constexpr std::size_t kParticles = 128;

  explicit Localiser(std::uint64_t seed, LocaliserParams p = {}) : p_(p), rng_(seed) {}

  /// Sets the estimate (kick-off: the robot is placed at a known spot, within `sigma` m).
  void reset(const Pose& pose, const Pose& odometry, double sigma = 0.05);

  /// One step: the odometry pose now (the filter applies its change since the last call, in the
  /// robot frame, so the odometry frame's own drift cancels) and the landmark sightings of this
  /// step. Returns the estimate. Non-finite input is refused and counted (the estimate is kept).
  Pose update(const Pose& odometry, std::span<const LandmarkSighting> seen);

  const Pose& pose() const { return estimate_; }
  /// Root-mean-square distance of the particles from the estimate (m): the filter's own uncertainty.
  double spread() const { return spread_; }
  const LocaliserStats& stats() const { return stats_; }

 private:
  struct Particle {
    Vec2 position = Vec2::Zero();
    double heading = 0.0;
    double weight = 1.0;
  };
  double gaussian();
  void clamp(Particle& q) const;
  void resample();
  void estimate();

  LocaliserParams p_;
  SplitMix64 rng_;
  bool started_ = false;
  std::array<Particle, kParticles> particles_{};
  Pose last_odometry_{};
  Pose estimate_{};
  double spread_ = 0.0;
  LocaliserStats stats_{};
  std::uint32_t poorly_explained_ = 0;
};

}  // namespace roleswap::behaviours
