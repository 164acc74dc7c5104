#include "roleswap/behaviours/localiser.hpp"

#include <algorithm>
#include <cmath>

namespace roleswap::behaviours {

double Localiser::gaussian() {
  // Box-Muller on the project's generator (std:: distributions differ between library versions).
  const double u1 = std::max(rng_.unit(), 1e-300), u2 = rng_.unit();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

void Localiser::clamp(Particle& q) const {
  q.position.x() = std::clamp(q.position.x(), -p_.bound_x, p_.bound_x);
  q.position.y() = std::clamp(q.position.y(), -p_.bound_y, p_.bound_y);
}

void Localiser::reset(const Pose& pose, const Pose& odometry, double sigma) {
  for (Particle& q : particles_) {
    q.position = pose.position + sigma * Vec2(gaussian(), gaussian());
    q.heading = wrap_angle(pose.heading + 0.5 * sigma * gaussian());
    q.weight = 1.0 / kParticles;
    clamp(q);
  }
  last_odometry_ = odometry;
  started_ = true;
  estimate();
}

void Localiser::resample() {
  // Low-variance (systematic) resampling.
  std::array<Particle, kParticles> next;
  const double step = 1.0 / kParticles;
  double u = rng_.unit() * step, c = particles_[0].weight;
  std::size_t i = 0;
  for (std::size_t m = 0; m < kParticles; ++m) {
    while (u > c && i + 1 < kParticles) c += particles_[++i].weight;
    next[m] = particles_[i];
    next[m].weight = step;
    u += step;
  }
  particles_ = next;
  ++stats_.resamples;
}

void Localiser::estimate() {
  Vec2 mean = Vec2::Zero();
  double s = 0.0, c = 0.0;
  for (const Particle& q : particles_) {
    mean += q.weight * q.position;
    s += q.weight * std::sin(q.heading);
    c += q.weight * std::cos(q.heading);
  }
  double var = 0.0;
  for (const Particle& q : particles_) var += q.weight * (q.position - mean).squaredNorm();
  estimate_.position = mean;
  estimate_.heading = std::atan2(s, c);
  spread_ = std::sqrt(var);
}

Pose Localiser::update(const Pose& odometry, std::span<const LandmarkSighting> seen) {
  if (!finite(odometry.position) || !std::isfinite(odometry.heading)) {
    ++stats_.sightings_refused;
    return estimate_;
  }
  if (!started_) reset(odometry, odometry);
  // Motion: the odometry's change in its own robot frame, replayed per particle with noise and slip.
  const Vec2 ego = rotated(odometry.position - last_odometry_.position, -last_odometry_.heading);
  const double turn = wrap_angle(odometry.heading - last_odometry_.heading);
  last_odometry_ = odometry;
  const double dist = ego.norm();
  if (dist > 1e-6 || std::abs(turn) > 1e-6) {
    for (Particle& q : particles_) {
      double share = 1.0;
      if (rng_.unit() < p_.slip_probability) share = p_.slip_min + (1.0 - p_.slip_min) * rng_.unit();
      const Vec2 moved = share * ego * (1.0 + p_.travel_noise * gaussian());
      const double turned = share * turn * (1.0 + p_.turn_noise * gaussian()) + p_.travel_turn_noise * dist * gaussian();
      q.position += rotated(moved, q.heading) + p_.turn_shift_noise * std::abs(turn) * Vec2(gaussian(), gaussian());
      q.heading = wrap_angle(q.heading + turned);
      clamp(q);
    }
  }
  // Sightings: weight by likelihood, then a few particles reset from the sighting itself.
  for (const LandmarkSighting& s : seen) {
    if (!std::isfinite(s.range) || !std::isfinite(s.bearing) || !finite(s.landmark) || s.range <= 0.0) {
      ++stats_.sightings_refused;
      continue;
    }
    ++stats_.sightings_used;
    const double sr = p_.range_sigma_rel * s.range + p_.range_sigma_abs;
    double total = 0.0, expected = 0.0;
    for (Particle& q : particles_) {
      const Vec2 d = s.landmark - q.position;
      const double er = (d.norm() - s.range) / sr;
      const double eb = wrap_angle(std::atan2(d.y(), d.x()) - q.heading - s.bearing) / p_.bearing_sigma;
      const double likelihood = std::exp(-0.5 * (er * er + eb * eb));
      expected += q.weight * likelihood;
      q.weight *= p_.outlier_weight + likelihood;
      total += q.weight;
    }
    if (!(total > 0.0)) total = 1.0;
    double ess_inv = 0.0;
    for (Particle& q : particles_) {
      q.weight /= total;
      ess_inv += q.weight * q.weight;
    }
    if (1.0 / ess_inv < kParticles / 2.0) resample();
    // Sensor resetting only when the cloud explains the sighting badly (the robot is lost).
    poorly_explained_ = expected < p_.lost_likelihood ? poorly_explained_ + 1 : 0;
    const std::size_t resets =
        poorly_explained_ >= p_.lost_after ? static_cast<std::size_t>(p_.reset_share * kParticles + 0.5) : 0;
    if (resets > 0) ++stats_.resets;
    for (std::size_t k = 0; k < resets; ++k) {
      Particle& q = particles_[rng_.below(kParticles)];
      const double heading = wrap_angle(2.0 * kPi * rng_.unit());
      const double range = s.range + sr * gaussian();
      q.heading = heading;
      q.position = s.landmark - from_polar(range, heading + s.bearing + p_.bearing_sigma * gaussian());
      clamp(q);
    }
  }
  estimate();
  return estimate_;
}

}  // namespace roleswap::behaviours
