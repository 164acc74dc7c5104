// Team-only communication (docs/security.md): the DDS Security configuration of a robot or monitor
// made by `roleswap-robot keys` (keys.hpp), and the HMAC mode for teams that cannot run DDS Security, in
// which every protocol sample carries HMAC-SHA-256 tags (roleswap/auth.hpp) in its `auth` field.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "roleswap/auth.hpp"
#include "roleswap/config.hpp"
#include "roleswap/transport/codec.hpp"

namespace roleswap::transport {

/// Where Cyclone's security plugins (libdds_security_{auth,ac,crypto}.so) live; Debian installs
/// them outside the loader's search path, so the configuration names them by full path.
std::string security_plugin_dir();

/// The identity of robot `r` inside a team directory ("robot<r>"); the monitor's is "monitor".
std::string robot_identity(RobotId r);

/// The Cyclone <Security> fragment for `identity` (a subdirectory of `team_dir` holding cert.pem,
/// key.pem, permissions.p7s) and the team's identity_ca.pem, permissions_ca.pem, governance.p7s.
/// To be composed with the loopback configuration (compose_config), never used instead of it.
/// Throws std::runtime_error naming the first missing file.
std::string security_config(const std::filesystem::path& team_dir, const std::string& identity);

/// The identity of the simulator's DDS mode ("sim"): one process hosts every robot's participant,
/// and Cyclone 0.10's access control holds one permissions document per process, so they share an
/// identity whose grant covers every robot's sender partitions (docs/security.md).
inline constexpr const char* kSimIdentity = "sim";

/// Reads a team key: a file of exactly 32 bytes. Throws std::runtime_error otherwise.
TeamKey load_team_key(const std::filesystem::path& path);

/// A sample carries one 16-byte tag per receiver (each over the wire image addressed to that
/// receiver, so the receiver set is authenticated too): at most 4 in the 64-byte `auth` field.
inline constexpr std::size_t kMaxTagsPerSample = 4;
struct SampleTags {
  std::uint8_t bytes[kMaxTagsPerSample * kTagSize] = {};
  std::uint32_t size = 0;
};

/// The tags of `m` sent to every robot in `to_mask` (at most kMaxTagsPerSample of them), in
/// ascending robot order.
SampleTags make_tags(const Message& m, std::uint16_t to_mask, std::uint8_t robots, const TeamKey& key);
/// Points `s.auth` at `tags` (which must outlive the write).
void attach_tags(ProtocolSample& s, SampleTags& tags);

/// from_sample() for the HMAC mode: the same checks, then the receiver's own tag is verified in
/// constant time (decode_authenticated). A missing or short tag list is `truncated`, a longer one
/// `oversized`, a tag that does not verify `bad_tag`.
Decoded from_authenticated_sample(const ProtocolSample& s, const TeamConfig& cfg, RobotId self, const TeamKey& key);

}  // namespace roleswap::transport
