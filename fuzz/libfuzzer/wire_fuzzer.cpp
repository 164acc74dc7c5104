// libFuzzer harness for the wire decoder: decode() and decode_authenticated() never crash, never
// read out of bounds, and a frame they accept re-encodes to exactly the bytes received.
//
// Input: 3 bytes of team configuration (harness_common.hpp), 1 mode byte, then the frame.
//   mode bit 0: fix up the CRC-32C of a 44-byte frame first (so that mutations reach the field checks)
//   mode bit 1: treat the rest as an authenticated frame (44 + 16 bytes), with a fixed team key
//   mode bit 2: with bit 1, recompute the tag first (so that mutations reach decode behind it)
#include <cstring>
#include <vector>

#include "harness_common.hpp"
#include "roleswap/auth.hpp"
#include "roleswap/wire.hpp"

using namespace roleswap;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzzing::ByteReader in{data, size};
  const TeamConfig cfg = fuzzing::team_from(in);
  const std::uint8_t mode = in.u8();
  std::vector<std::uint8_t> frame(data + std::min(in.pos, size), data + size);
  TeamKey key;
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i * 7 + 1);

  if (mode & 2) {
    if ((mode & 4) && frame.size() == kAuthWireSize) {
      if (mode & 1) {
        const std::uint32_t crc = crc32c(frame.data(), 40);
        for (int k = 0; k < 4; ++k) frame[40 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
      }
      const Sha256Digest t = auth_detail::tag(key, frame.data());
      std::memcpy(frame.data() + kWireSize, t.data(), kTagSize);
    }
    const Decoded d = decode_authenticated(frame.data(), frame.size(), cfg, key);
    if (d.ok()) {
      const AuthWireBuffer again = encode_authenticated(d.message, cfg.robots, key);
      ROLESWAP_FUZZ_CHECK(frame.size() == kAuthWireSize);
      ROLESWAP_FUZZ_CHECK(std::memcmp(again.data(), frame.data(), kAuthWireSize) == 0);
    } else {
      ROLESWAP_FUZZ_CHECK(static_cast<std::uint8_t>(d.error) < kDecodeErrorCount);
    }
    return 0;
  }

  if ((mode & 1) && frame.size() == kWireSize) {
    const std::uint32_t crc = crc32c(frame.data(), 40);
    for (int k = 0; k < 4; ++k) frame[40 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
  }
  const Decoded d = decode(frame.data(), frame.size(), cfg);
  if (!d.ok()) {
    ROLESWAP_FUZZ_CHECK(static_cast<std::uint8_t>(d.error) < kDecodeErrorCount);
    return 0;
  }
  const Message& m = d.message;
  const WireBuffer again = encode(m, cfg.robots);
  ROLESWAP_FUZZ_CHECK(frame.size() == kWireSize);
  ROLESWAP_FUZZ_CHECK(std::memcmp(again.data(), frame.data(), kWireSize) == 0);
  // What the decoder promises about an accepted message.
  ROLESWAP_FUZZ_CHECK(m.team == cfg.team_id);
  ROLESWAP_FUZZ_CHECK(m.from < cfg.robots && m.to < cfg.robots && m.from != m.to);
  ROLESWAP_FUZZ_CHECK(m.attempt.initiator < cfg.robots);
  ROLESWAP_FUZZ_CHECK(m.role == kNoRole || m.role < cfg.roles);
  const auto type = static_cast<std::uint8_t>(m.type);
  ROLESWAP_FUZZ_CHECK(type >= 1 && type < kMsgTypeCount);
  if (m.type == MsgType::swap)
    ROLESWAP_FUZZ_CHECK(check_assignment(cfg, m.plan, false) == AssignmentError::ok);
  // Decoding is a function: the same bytes decode to the same message.
  const Decoded twice = decode(again, cfg);
  ROLESWAP_FUZZ_CHECK(twice.ok() && twice.message == m);
  return 0;
}
