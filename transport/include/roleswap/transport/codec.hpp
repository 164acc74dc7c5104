// Conversion between the core's values and DDS samples, and the validation every received sample
// goes through before anything acts on it.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "roleswap/config.hpp"
#include "roleswap/message.hpp"
#include "roleswap/wire.hpp"
#include "roleswap_msgs.h"

namespace roleswap::transport {

using ProtocolSample = roleswap_dds_ProtocolSample;
using RoleAnnouncementSample = roleswap_dds_RoleAnnouncement;

/// Bit r set: robot r. Robots are 0..15, so a team fits in 16 bits.
inline constexpr std::uint16_t robot_bit(RobotId r) { return static_cast<std::uint16_t>(1u << r); }

/// The sample carrying `m` to every robot in `to_mask` (m.to is ignored), for a team of `robots`.
ProtocolSample to_sample(const Message& m, std::uint16_t to_mask, std::uint8_t robots);

/// True when `a` and `b` differ at most in the receiver: they can travel as one sample.
bool same_but_receiver(const Message& a, const Message& b);

/// Validates a received sample for robot `self` of team `cfg` and extracts the message addressed to
/// it. The checks are exactly wire.hpp's decoder (the sample is converted to the wire image and
/// run through roleswap::decode), plus the sample-only fields: the receiver set must name only
/// robots of the team, include `self`, exclude the sender; the reserved `auth` must be empty.
Decoded from_sample(const ProtocolSample& s, const TeamConfig& cfg, RobotId self);

/// A role announcement, as values.
struct Announcement {
  std::uint16_t team = 0;
  RobotId robot = kNoRobot;
  std::uint16_t incarnation = 0;
  std::uint32_t counter = 0;
  RoleId role = kNoRole;
  std::uint8_t robots = 0;
  Attempt attempt{};
  bool leaving = false;
};

enum class AnnouncementError : std::uint8_t {
  ok = 0,
  wrong_team,
  wrong_team_size,
  unknown_robot,
  role_out_of_range,
  bad_attempt,  ///< an attempt that names a robot outside the team
};
const char* to_string(AnnouncementError e);

RoleAnnouncementSample to_sample(const Announcement& a);
/// Validates an announcement for team `cfg`; `out` is only meaningful when ok is returned.
AnnouncementError from_sample(const RoleAnnouncementSample& s, const TeamConfig& cfg, Announcement& out);

/// Counts refusals by reason name (low rate: a map is fine).
using ReasonCounts = std::map<std::string, std::uint64_t>;

}  // namespace roleswap::transport
