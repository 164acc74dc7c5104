// The wire format: round trips, and every way bytes can be wrong.
#include <gtest/gtest.h>

#include "team_harness.hpp"

namespace roleswap::testing {
namespace {

Message sample(MsgType type) {
  Message m;
  m.type = type;
  m.team = 1;
  m.from = sent_by_initiator(type) ? 1 : 2;
  m.to = sent_by_initiator(type) ? 2 : 1;
  m.sender_incarnation = 3;
  m.attempt = Attempt{12345, 3, 1};
  if (type == MsgType::ack_lock) m.role = 2;
  if (type == MsgType::nack) {
    m.detail = static_cast<std::uint8_t>(NackReason::busy);
    m.hint_seq = 99;
  }
  if (type == MsgType::swap) m.plan = paper_swap();
  return m;
}

const TeamConfig kTeam = four_robots();

TEST(Wire, EveryTypeRoundTrips) {
  for (std::uint8_t t = 1; t < kMsgTypeCount; ++t) {
    const Message m = sample(static_cast<MsgType>(t));
    const WireBuffer b = encode(m, kTeam.robots);
    const Decoded d = decode(b, kTeam);
    ASSERT_TRUE(d.ok()) << to_string(m.type) << ": " << to_string(d.error);
    EXPECT_EQ(d.message, m) << to_string(m.type);
  }
}

TEST(Wire, LayoutIsFixedAndLittleEndian) {
  const WireBuffer b = encode(sample(MsgType::lock), kTeam.robots);
  EXPECT_EQ(b.size(), 44u);
  EXPECT_EQ(b[0], 'R');
  EXPECT_EQ(b[1], 'W');
  EXPECT_EQ(b[2], kWireVersion);
  EXPECT_EQ(b[3], 1);                      // LOCK
  EXPECT_EQ(b[10] | (b[11] << 8), 12345);  // sequence number, low bytes first
  EXPECT_EQ(crc32c(reinterpret_cast<const std::uint8_t*>("123456789"), 9), 0xE3069283u);  // CRC-32C check value
}

struct BadCase {
  const char* name;
  DecodeError expected;
  void (*mutate)(Message&);
};

TEST(Wire, RejectsBadFieldsWithAReason) {
  const BadCase cases[] = {
      {"foreign team", DecodeError::wrong_team, [](Message& m) { m.team = 2; }},
      {"unknown sender", DecodeError::unknown_robot, [](Message& m) { m.from = 4; }},
      {"unknown receiver", DecodeError::unknown_robot, [](Message& m) { m.to = 200; }},
      {"unknown initiator", DecodeError::unknown_robot, [](Message& m) { m.attempt.initiator = 7; }},
      {"to self", DecodeError::sender_is_receiver, [](Message& m) { m.to = m.from; }},
      {"role out of range", DecodeError::role_out_of_range, [](Message& m) { m.role = 4; }},
      {"lock from a non-initiator", DecodeError::inconsistent, [](Message& m) { m.attempt.initiator = 3; }},
      {"plan on a lock", DecodeError::inconsistent, [](Message& m) { m.plan[0] = 0; }},
  };
  for (const BadCase& c : cases) {
    Message m = sample(MsgType::lock);
    c.mutate(m);
    const Decoded d = decode(encode(m, kTeam.robots), kTeam);
    EXPECT_EQ(d.error, c.expected) << c.name << " gave " << to_string(d.error);
  }
  Message swap = sample(MsgType::swap);
  swap.plan[2] = 9;
  EXPECT_EQ(decode(encode(swap, kTeam.robots), kTeam).error, DecodeError::bad_assignment);
  swap = sample(MsgType::swap);
  swap.plan[3] = swap.plan[2];
  EXPECT_EQ(decode(encode(swap, kTeam.robots), kTeam).error, DecodeError::bad_assignment);
  swap = sample(MsgType::swap);
  swap.plan[9] = 0;  // a role for a robot past the team
  EXPECT_EQ(decode(encode(swap, kTeam.robots), kTeam).error, DecodeError::bad_assignment);
  Message nack = sample(MsgType::nack);
  nack.detail = 9;
  EXPECT_EQ(decode(encode(nack, kTeam.robots), kTeam).error, DecodeError::inconsistent);
  EXPECT_EQ(decode(encode(sample(MsgType::lock), 5), kTeam).error, DecodeError::wrong_team_size);
}

TEST(Wire, RejectsBadFraming) {
  WireBuffer b = encode(sample(MsgType::swap), kTeam.robots);
  EXPECT_EQ(decode(b.data(), 43, kTeam).error, DecodeError::truncated);
  EXPECT_EQ(decode(b.data(), 0, kTeam).error, DecodeError::truncated);
  std::uint8_t longer[45] = {};
  std::copy(b.begin(), b.end(), longer);
  EXPECT_EQ(decode(longer, 45, kTeam).error, DecodeError::oversized);
  WireBuffer bad = b;
  bad[0] = 'X';
  EXPECT_EQ(decode(bad, kTeam).error, DecodeError::bad_magic);
  bad = b;
  bad[2] = 2;
  EXPECT_EQ(decode(bad, kTeam).error, DecodeError::bad_version);
  bad = b;
  bad[3] = 0;
  // the type byte is covered by the checksum: re-seal it to reach the type check
  const std::uint32_t crc = crc32c(bad.data(), 40);
  for (int k = 0; k < 4; ++k) bad[40 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
  EXPECT_EQ(decode(bad, kTeam).error, DecodeError::bad_type);
}

TEST(Wire, EverySingleBitFlipIsDetected) {
  const WireBuffer b = encode(sample(MsgType::swap), kTeam.robots);
  for (std::size_t byte = 0; byte < b.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit) {
      WireBuffer f = b;
      f[byte] = static_cast<std::uint8_t>(f[byte] ^ (1u << bit));
      EXPECT_FALSE(decode(f, kTeam).ok()) << "byte " << byte << " bit " << bit;
    }
}

}  // namespace
}  // namespace roleswap::testing
