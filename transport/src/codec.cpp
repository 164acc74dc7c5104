#include "roleswap/transport/codec.hpp"

#include <cstring>

namespace roleswap::transport {

ProtocolSample to_sample(const Message& m, std::uint16_t to_mask, std::uint8_t robots) {
  ProtocolSample s{};
  s.version = kWireVersion;
  s.type = static_cast<std::uint8_t>(m.type);
  s.team = m.team;
  s.from = m.from;
  s.to_mask = to_mask;
  s.sender_incarnation = m.sender_incarnation;
  s.attempt_seq = m.attempt.seq;
  s.attempt_incarnation = m.attempt.incarnation;
  s.attempt_initiator = m.attempt.initiator;
  s.role = m.role;
  s.detail = m.detail;
  s.robots = robots;
  s.hint_seq = m.hint_seq;
  for (std::size_t r = 0; r < kMaxRobots; ++r) s.plan[r] = m.plan[r];
  s.auth._maximum = 0;
  s.auth._length = 0;
  s.auth._buffer = nullptr;
  s.auth._release = false;
  return s;
}

bool same_but_receiver(const Message& a, const Message& b) {
  Message c = b;
  c.to = a.to;
  return a == c;
}

Decoded from_sample(const ProtocolSample& s, const TeamConfig& cfg, RobotId self) {
  if (s.version != kWireVersion) return {DecodeError::bad_version, {}};
  const std::uint16_t team_mask = static_cast<std::uint16_t>((1u << cfg.robots) - 1u);
  if (s.to_mask & ~team_mask) return {DecodeError::unknown_robot, {}};
  if (s.from < kMaxRobots && (s.to_mask & robot_bit(s.from))) return {DecodeError::sender_is_receiver, {}};
  if (!(s.to_mask & robot_bit(self))) return {DecodeError::inconsistent, {}};  // not for us (filtered normally)
  if (s.auth._length != 0) return {DecodeError::inconsistent, {}};              // reserved in version 1
  // Rebuild the wire image of the copy addressed to us and let the core's decoder judge it, so that
  // DDS samples and wire bytes are validated by one and the same code.
  WireBuffer b{};
  std::size_t i = 0;
  auto put = [&](std::uint64_t v, int bytes) {
    for (int k = 0; k < bytes; ++k) b[i++] = static_cast<std::uint8_t>(v >> (8 * k));
  };
  put('R', 1);
  put('W', 1);
  put(s.version, 1);
  put(s.type, 1);
  put(s.team, 2);
  put(s.from, 1);
  put(self, 1);
  put(s.sender_incarnation, 2);
  put(s.attempt_seq, 4);
  put(s.attempt_incarnation, 2);
  put(s.attempt_initiator, 1);
  put(s.role, 1);
  put(s.detail, 1);
  put(s.robots, 1);
  put(s.hint_seq, 4);
  for (std::size_t r = 0; r < kMaxRobots; ++r) put(s.plan[r], 1);
  put(crc32c(b.data(), 40), 4);
  return decode(b, cfg);
}

const char* to_string(AnnouncementError e) {
  switch (e) {
    case AnnouncementError::ok: return "ok";
    case AnnouncementError::wrong_team: return "wrong-team";
    case AnnouncementError::wrong_team_size: return "wrong-team-size";
    case AnnouncementError::unknown_robot: return "unknown-robot";
    case AnnouncementError::role_out_of_range: return "role-out-of-range";
    case AnnouncementError::bad_attempt: return "bad-attempt";
  }
  return "?";
}

RoleAnnouncementSample to_sample(const Announcement& a) {
  RoleAnnouncementSample s{};
  s.team = a.team;
  s.robot = a.robot;
  s.incarnation = a.incarnation;
  s.counter = a.counter;
  s.role = a.role;
  s.robots = a.robots;
  s.attempt_seq = a.attempt.seq;
  s.attempt_incarnation = a.attempt.incarnation;
  s.attempt_initiator = a.attempt.initiator;
  s.leaving = a.leaving;
  return s;
}

AnnouncementError from_sample(const RoleAnnouncementSample& s, const TeamConfig& cfg, Announcement& out) {
  if (s.team != cfg.team_id) return AnnouncementError::wrong_team;
  if (s.robots != cfg.robots) return AnnouncementError::wrong_team_size;
  if (s.robot >= cfg.robots) return AnnouncementError::unknown_robot;
  if (s.role != kNoRole && s.role >= cfg.roles) return AnnouncementError::role_out_of_range;
  if (s.attempt_initiator != kNoRobot && s.attempt_initiator >= cfg.robots) return AnnouncementError::bad_attempt;
  out.team = s.team;
  out.robot = s.robot;
  out.incarnation = s.incarnation;
  out.counter = s.counter;
  out.role = s.role;
  out.robots = s.robots;
  out.attempt = Attempt{s.attempt_seq, s.attempt_incarnation, s.attempt_initiator};
  out.leaving = s.leaving;
  return AnnouncementError::ok;
}

}  // namespace roleswap::transport
