// Defence in depth for teams that cannot run DDS Security: an HMAC-SHA-256 tag over every wire
// frame with a team key, verified in constant time, and a roster that refuses messages from an
// earlier incarnation of a robot. Standard library only (SHA-256 per FIPS 180-4, HMAC per RFC 2104).
//
// What it stops and what it does not (docs/security.md): a stranger without the key cannot forge,
// alter or truncate a message; replays of old authentic messages are refused by the protocol's
// attempt numbers (hardened) and by the roster's incarnations; a teammate holding the key is trusted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "roleswap/config.hpp"
#include "roleswap/message.hpp"
#include "roleswap/wire.hpp"

namespace roleswap {

using Sha256Digest = std::array<std::uint8_t, 32>;

/// SHA-256, incremental.
class Sha256 {
 public:
  constexpr Sha256() = default;
  constexpr void update(const std::uint8_t* data, std::size_t size) {
    for (std::size_t i = 0; i < size; ++i) {
      block_[fill_++] = data[i];
      if (fill_ == 64) {
        compress();
        fill_ = 0;
      }
    }
    bytes_ += size;
  }
  constexpr Sha256Digest finish() {
    const std::uint64_t bits = bytes_ * 8;
    const std::uint8_t one = 0x80, zero = 0;
    update(&one, 1);
    while (fill_ != 56) update(&zero, 1);
    std::uint8_t length[8] = {};
    for (int k = 0; k < 8; ++k) length[k] = static_cast<std::uint8_t>(bits >> (56 - 8 * k));
    update(length, 8);
    Sha256Digest d{};
    for (int w = 0; w < 8; ++w)
      for (int k = 0; k < 4; ++k) d[static_cast<std::size_t>(4 * w + k)] = static_cast<std::uint8_t>(h_[w] >> (24 - 8 * k));
    return d;
  }

 private:
  static constexpr std::uint32_t rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }
  constexpr void compress() {
    constexpr std::uint32_t k[64] = {
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
        0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
        0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
        0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
        0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
        0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
        0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};
    std::uint32_t w[64] = {};
    for (int i = 0; i < 16; ++i)
      w[i] = std::uint32_t{block_[4 * i]} << 24 | std::uint32_t{block_[4 * i + 1]} << 16 |
             std::uint32_t{block_[4 * i + 2]} << 8 | std::uint32_t{block_[4 * i + 3]};
    for (int i = 16; i < 64; ++i) {
      const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    std::uint32_t a = h_[0], b = h_[1], c = h_[2], d = h_[3], e = h_[4], f = h_[5], g = h_[6], h = h_[7];
    for (int i = 0; i < 64; ++i) {
      const std::uint32_t t1 = h + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + k[i] + w[i];
      const std::uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
      h = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    h_[0] += a;
    h_[1] += b;
    h_[2] += c;
    h_[3] += d;
    h_[4] += e;
    h_[5] += f;
    h_[6] += g;
    h_[7] += h;
  }

  std::uint32_t h_[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::uint8_t block_[64] = {};
  std::size_t fill_ = 0;
  std::uint64_t bytes_ = 0;
};

inline constexpr Sha256Digest sha256(const std::uint8_t* data, std::size_t size) {
  Sha256 s;
  s.update(data, size);
  return s.finish();
}

/// HMAC-SHA-256 (RFC 2104) with a key of any length.
inline constexpr Sha256Digest hmac_sha256(const std::uint8_t* key, std::size_t key_size, const std::uint8_t* data,
                                          std::size_t size) {
  std::uint8_t k[64] = {};
  if (key_size > 64) {
    const Sha256Digest kd = sha256(key, key_size);
    for (std::size_t i = 0; i < kd.size(); ++i) k[i] = kd[i];
  } else {
    for (std::size_t i = 0; i < key_size; ++i) k[i] = key[i];
  }
  std::uint8_t pad[64] = {};
  for (int i = 0; i < 64; ++i) pad[i] = static_cast<std::uint8_t>(k[i] ^ 0x36);
  Sha256 inner;
  inner.update(pad, 64);
  inner.update(data, size);
  const Sha256Digest inner_digest = inner.finish();
  for (int i = 0; i < 64; ++i) pad[i] = static_cast<std::uint8_t>(k[i] ^ 0x5c);
  Sha256 outer;
  outer.update(pad, 64);
  outer.update(inner_digest.data(), inner_digest.size());
  return outer.finish();
}

/// Compares without an early exit, so that the time taken does not tell how many bytes matched.
inline bool constant_time_equal(const std::uint8_t* a, const std::uint8_t* b, std::size_t size) {
  volatile std::uint8_t diff = 0;
  for (std::size_t i = 0; i < size; ++i) diff = static_cast<std::uint8_t>(diff | (a[i] ^ b[i]));
  return diff == 0;
}

/// A team's shared secret: 32 random bytes, given to every robot of the team and nobody else.
struct TeamKey {
  std::array<std::uint8_t, 32> bytes{};
};

/// The authenticated frame: the 44-byte wire frame followed by the first 16 bytes of
/// HMAC-SHA-256(key, "roleswap-v1" || frame).
inline constexpr std::size_t kTagSize = 16;
inline constexpr std::size_t kAuthWireSize = kWireSize + kTagSize;
using AuthWireBuffer = std::array<std::uint8_t, kAuthWireSize>;

namespace auth_detail {
inline constexpr std::uint8_t kContext[] = {'r', 'o', 'l', 'e', 's', 'w', 'a', 'p', '-', 'v', '1'};
inline constexpr Sha256Digest tag(const TeamKey& key, const std::uint8_t* frame) {
  std::uint8_t input[sizeof(kContext) + kWireSize] = {};
  for (std::size_t i = 0; i < sizeof(kContext); ++i) input[i] = kContext[i];
  for (std::size_t i = 0; i < kWireSize; ++i) input[sizeof(kContext) + i] = frame[i];
  return hmac_sha256(key.bytes.data(), key.bytes.size(), input, sizeof input);
}
}  // namespace auth_detail

inline constexpr AuthWireBuffer encode_authenticated(const Message& m, std::uint8_t robots, const TeamKey& key) {
  const WireBuffer frame = encode(m, robots);
  const Sha256Digest t = auth_detail::tag(key, frame.data());
  AuthWireBuffer out{};
  for (std::size_t i = 0; i < kWireSize; ++i) out[i] = frame[i];
  for (std::size_t i = 0; i < kTagSize; ++i) out[kWireSize + i] = t[i];
  return out;
}

/// Verifies the tag first (in constant time), then decodes. A bad tag is reported as
/// DecodeError::bad_tag whatever else is wrong with the bytes.
inline Decoded decode_authenticated(const std::uint8_t* data, std::size_t size, const TeamConfig& cfg,
                                    const TeamKey& key) {
  if (size < kAuthWireSize) return {DecodeError::truncated, {}};
  if (size > kAuthWireSize) return {DecodeError::oversized, {}};
  const Sha256Digest t = auth_detail::tag(key, data);
  if (!constant_time_equal(t.data(), data + kWireSize, kTagSize)) return {DecodeError::bad_tag, {}};
  return decode(data, kWireSize, cfg);
}

/// Why the roster refused a message.
enum class RosterVerdict : std::uint8_t {
  admitted = 0,
  not_on_roster,    ///< a robot id outside the team
  old_incarnation,  ///< from an earlier life of its sender: a replay
};

inline constexpr const char* to_string(RosterVerdict v) {
  switch (v) {
    case RosterVerdict::admitted: return "admitted";
    case RosterVerdict::not_on_roster: return "not-on-roster";
    case RosterVerdict::old_incarnation: return "old-incarnation";
  }
  return "?";
}

/// The team's roster as one robot sees it: the newest incarnation heard from each teammate. A
/// message from an older incarnation of its sender is a replay of something sent before a restart.
/// Kept beside the node by the host (it is not protocol state, and the model checker does not need it).
class Roster {
 public:
  constexpr explicit Roster(std::uint8_t robots) : robots_(robots) {}
  constexpr RosterVerdict admit(const Message& m) {
    if (m.from >= robots_) return RosterVerdict::not_on_roster;
    std::uint16_t& newest = newest_[m.from];
    if (m.sender_incarnation < newest) return RosterVerdict::old_incarnation;
    newest = m.sender_incarnation;
    return RosterVerdict::admitted;
  }
  constexpr std::uint16_t newest(RobotId r) const { return newest_[r]; }

 private:
  std::uint8_t robots_;
  std::array<std::uint16_t, kMaxRobots> newest_{};
};

}  // namespace roleswap
