// Team-level helpers shared by the robot program, the tests and the benchmark: the default team of
// the paper (goalie pinned), random proposals, and a robot's durable state on disk.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "roleswap/config.hpp"
#include "roleswap/node.hpp"
#include "roleswap/rng.hpp"

namespace roleswap::transport {

/// The paper's team: `robots` robots, as many roles, robot i starts with role i, and (unless
/// `pin_goalie` is false) role 0, the goalie, pinned to robot 0 (the Hammerheads' goalie is a
/// different robot and never swaps).
TeamConfig paper_team(std::uint16_t team_id, std::uint8_t robots, Variant variant, bool pin_goalie = true);

/// A random complete assignment for `cfg`: pinned roles stay with their pins, the other roles are
/// permuted uniformly over the other robots; when possible it differs from `current`.
Assignment random_proposal(const TeamConfig& cfg, const Assignment& current, SplitMix64& rng);

/// A robot's durable state in `dir`/robot-<team>-<id>.state (a small binary record with a CRC).
class DurableFile {
 public:
  DurableFile(std::filesystem::path dir, std::uint16_t team, RobotId self, bool sync);
  /// The stored state, nullopt when there is none yet. Throws std::runtime_error when the file
  /// exists but is damaged or belongs to another robot.
  std::optional<Durable> load() const;
  /// Replaces the stored state (write to a temporary, [fsync,] rename: a crash leaves the old or
  /// the new record, never a torn one). Throws std::runtime_error on I/O errors.
  void store(const Durable& d) const;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::uint16_t team_;
  RobotId self_;
  bool sync_;
};

}  // namespace roleswap::transport
