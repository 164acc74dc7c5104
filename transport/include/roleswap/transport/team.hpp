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

/// A robot's durable state in `dir`/robot-<team>-<id>.state: two slots of 32 bytes, each a record
/// with a generation number and a CRC-32C, written alternately with one pwrite (plus fdatasync when
/// `sync`). A crash in the middle of a write can only damage the slot being written; load() takes
/// the valid slot with the higher generation. A write costs microseconds, not a file creation and a
/// rename, because it sits on the critical path of every swap (hardened: LOCK, decision).
class DurableFile {
 public:
  DurableFile(std::filesystem::path dir, std::uint16_t team, RobotId self, bool sync);
  ~DurableFile();
  DurableFile(const DurableFile&) = delete;
  DurableFile& operator=(const DurableFile&) = delete;
  /// The stored state, nullopt when there is none yet. Throws std::runtime_error when the file
  /// exists but holds no valid record of this robot (damaged, or another robot's).
  std::optional<Durable> load();
  /// Records `d`. Throws std::runtime_error on I/O errors.
  void store(const Durable& d);
  const std::filesystem::path& path() const { return path_; }

 private:
  void open_for_writing();
  std::filesystem::path path_;
  std::uint16_t team_;
  RobotId self_;
  bool sync_;
  int fd_ = -1;
  std::uint32_t generation_ = 0;
};

}  // namespace roleswap::transport
