// The wire format: a versioned, fixed-size, little-endian encoding of every protocol message.
//
//  offset size field
//   0     2    magic "RW"
//   2     1    version (1)
//   3     1    type (MsgType)
//   4     2    team id
//   6     1    sender robot id
//   7     1    receiver robot id
//   8     2    sender incarnation
//  10     4    attempt sequence number
//  14     2    attempt initiator's incarnation
//  16     1    attempt initiator robot id
//  17     1    role (ACKLOCK) or 0xFF
//  18     1    detail (NACK reason; outcome: acknowledgement wanted)
//  19     1    team size (robots)
//  20     4    hint sequence number (NACK)
//  24    16    assignment: role per robot (SWAP), 0xFF = none
//  40     4    CRC-32C of bytes 0..39
//  = 44 bytes
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "roleswap/config.hpp"
#include "roleswap/message.hpp"

namespace roleswap {

inline constexpr std::size_t kWireSize = 44;
inline constexpr std::uint8_t kWireVersion = 1;
using WireBuffer = std::array<std::uint8_t, kWireSize>;

/// Why bytes are not a message for this team, or ok.
enum class DecodeError : std::uint8_t {
  ok = 0,
  truncated,          ///< fewer bytes than a message
  oversized,          ///< more bytes than a message
  bad_magic,
  bad_version,
  bad_checksum,       ///< corrupted in transit
  bad_type,
  wrong_team,         ///< another team's message (or a stranger's)
  wrong_team_size,    ///< the sender thinks the team has another size
  unknown_robot,      ///< sender, receiver or initiator outside the team
  sender_is_receiver,
  role_out_of_range,
  bad_assignment,     ///< an assignment entry outside the roles, or a role past the team size
  inconsistent,       ///< fields that contradict the message type
  bad_tag,            ///< authenticated frame (auth.hpp) whose HMAC does not verify
};
inline constexpr std::uint8_t kDecodeErrorCount = 15;

inline constexpr const char* to_string(DecodeError e) {
  switch (e) {
    case DecodeError::ok: return "ok";
    case DecodeError::truncated: return "truncated";
    case DecodeError::oversized: return "oversized";
    case DecodeError::bad_magic: return "bad-magic";
    case DecodeError::bad_version: return "bad-version";
    case DecodeError::bad_checksum: return "bad-checksum";
    case DecodeError::bad_type: return "bad-type";
    case DecodeError::wrong_team: return "wrong-team";
    case DecodeError::wrong_team_size: return "wrong-team-size";
    case DecodeError::unknown_robot: return "unknown-robot";
    case DecodeError::sender_is_receiver: return "sender-is-receiver";
    case DecodeError::role_out_of_range: return "role-out-of-range";
    case DecodeError::bad_assignment: return "bad-assignment";
    case DecodeError::inconsistent: return "inconsistent";
    case DecodeError::bad_tag: return "bad-tag";
  }
  return "?";
}

namespace wire_detail {
// CRC-32C (Castagnoli), reflected, table-driven.
inline constexpr std::array<std::uint32_t, 256> crc32c_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[i] = c;
  }
  return t;
}
inline constexpr std::array<std::uint32_t, 256> kCrcTable = crc32c_table();
}  // namespace wire_detail

inline constexpr std::uint32_t crc32c(const std::uint8_t* data, std::size_t size) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = wire_detail::kCrcTable[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

/// Encodes `m` for a team of `robots`. Never fails: every Message value has an encoding.
inline constexpr WireBuffer encode(const Message& m, std::uint8_t robots) {
  WireBuffer b{};
  std::size_t i = 0;
  auto put = [&](std::uint64_t v, int bytes) {
    for (int k = 0; k < bytes; ++k) b[i++] = static_cast<std::uint8_t>(v >> (8 * k));
  };
  put('R', 1);
  put('W', 1);
  put(kWireVersion, 1);
  put(static_cast<std::uint8_t>(m.type), 1);
  put(m.team, 2);
  put(m.from, 1);
  put(m.to, 1);
  put(m.sender_incarnation, 2);
  put(m.attempt.seq, 4);
  put(m.attempt.incarnation, 2);
  put(m.attempt.initiator, 1);
  put(m.role, 1);
  put(m.detail, 1);
  put(robots, 1);
  put(m.hint_seq, 4);
  for (std::size_t r = 0; r < kMaxRobots; ++r) put(m.plan[r], 1);
  put(crc32c(b.data(), 40), 4);
  return b;
}

struct Decoded {
  DecodeError error = DecodeError::ok;
  Message message{};
  constexpr bool ok() const { return error == DecodeError::ok; }
};

/// Decodes bytes received by a robot of team `cfg`. Anything malformed, truncated, corrupted, out of
/// range or from another team is refused with a reason; the message is only valid when ok().
inline constexpr Decoded decode(const std::uint8_t* data, std::size_t size, const TeamConfig& cfg) {
  Decoded d;
  if (size < kWireSize) return {DecodeError::truncated, {}};
  if (size > kWireSize) return {DecodeError::oversized, {}};
  if (data[0] != 'R' || data[1] != 'W') return {DecodeError::bad_magic, {}};
  if (data[2] != kWireVersion) return {DecodeError::bad_version, {}};
  std::size_t i = 0;
  auto get = [&](int bytes) {
    std::uint64_t v = 0;
    for (int k = 0; k < bytes; ++k) v |= std::uint64_t{data[i++]} << (8 * k);
    return v;
  };
  i = 40;
  if (static_cast<std::uint32_t>(get(4)) != crc32c(data, 40)) return {DecodeError::bad_checksum, {}};
  i = 3;
  const auto type = static_cast<std::uint8_t>(get(1));
  if (type < 1 || type >= kMsgTypeCount) return {DecodeError::bad_type, {}};
  Message& m = d.message;
  m.type = static_cast<MsgType>(type);
  m.team = static_cast<std::uint16_t>(get(2));
  m.from = static_cast<RobotId>(get(1));
  m.to = static_cast<RobotId>(get(1));
  m.sender_incarnation = static_cast<std::uint16_t>(get(2));
  m.attempt.seq = static_cast<std::uint32_t>(get(4));
  m.attempt.incarnation = static_cast<std::uint16_t>(get(2));
  m.attempt.initiator = static_cast<RobotId>(get(1));
  m.role = static_cast<RoleId>(get(1));
  m.detail = static_cast<std::uint8_t>(get(1));
  const auto robots = static_cast<std::uint8_t>(get(1));
  m.hint_seq = static_cast<std::uint32_t>(get(4));
  for (std::size_t r = 0; r < kMaxRobots; ++r) m.plan[r] = static_cast<RoleId>(get(1));

  if (m.team != cfg.team_id) return {DecodeError::wrong_team, {}};
  if (robots != cfg.robots) return {DecodeError::wrong_team_size, {}};
  if (m.from >= cfg.robots || m.to >= cfg.robots || m.attempt.initiator >= cfg.robots)
    return {DecodeError::unknown_robot, {}};
  if (m.from == m.to) return {DecodeError::sender_is_receiver, {}};
  if (m.role != kNoRole && m.role >= cfg.roles) return {DecodeError::role_out_of_range, {}};
  if (sent_by_initiator(m.type) ? m.attempt.initiator != m.from : m.attempt.initiator != m.to)
    return {DecodeError::inconsistent, {}};
  if (m.type == MsgType::swap) {
    if (check_assignment(cfg, m.plan, /*require_complete=*/false) != AssignmentError::ok)
      return {DecodeError::bad_assignment, {}};
  } else {
    for (std::size_t r = 0; r < kMaxRobots; ++r)
      if (m.plan[r] != kNoRole) return {DecodeError::inconsistent, {}};
  }
  if (m.type == MsgType::nack && m.detail != static_cast<std::uint8_t>(NackReason::busy) &&
      m.detail != static_cast<std::uint8_t>(NackReason::stale))
    return {DecodeError::inconsistent, {}};
  return d;
}

inline constexpr Decoded decode(const WireBuffer& b, const TeamConfig& cfg) {
  return decode(b.data(), b.size(), cfg);
}

}  // namespace roleswap
