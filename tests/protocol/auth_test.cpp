// SHA-256, HMAC-SHA-256, authenticated frames and the roster.
#include <gtest/gtest.h>

#include <string>

#include "team_harness.hpp"

namespace roleswap::testing {
namespace {

std::string hex(const Sha256Digest& d, std::size_t n = 32) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += digits[d[i] >> 4];
    s += digits[d[i] & 15];
  }
  return s;
}
const std::uint8_t* bytes(const std::string& s) { return reinterpret_cast<const std::uint8_t*>(s.data()); }

TEST(Sha256, KnownAnswers) {  // FIPS 180-4 examples
  EXPECT_EQ(hex(sha256(bytes(""), 0)), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(hex(sha256(bytes("abc"), 3)), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two_blocks = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  EXPECT_EQ(hex(sha256(bytes(two_blocks), two_blocks.size())),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(HmacSha256, Rfc4231Vectors) {
  const std::string key1(20, '\x0b');
  EXPECT_EQ(hex(hmac_sha256(bytes(key1), key1.size(), bytes("Hi There"), 8)),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  const std::string data2 = "what do ya want for nothing?";
  EXPECT_EQ(hex(hmac_sha256(bytes("Jefe"), 4, bytes(data2), data2.size())),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  const std::string key6(131, '\xaa');  // a key longer than the block is hashed first
  const std::string data6 = "Test Using Larger Than Block-Size Key - Hash Key First";
  EXPECT_EQ(hex(hmac_sha256(bytes(key6), key6.size(), bytes(data6), data6.size())),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
}

class Authenticated : public ::testing::Test {
 protected:
  TeamConfig cfg = four_robots();
  TeamKey key;
  Message msg;
  void SetUp() override {
    for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i * 7 + 1);
    msg.type = MsgType::swap;
    msg.team = cfg.team_id;
    msg.from = 1;
    msg.to = 3;
    msg.attempt = Attempt{4, 0, 1};
    msg.plan = paper_swap();
  }
};

TEST_F(Authenticated, RoundTrips) {
  const AuthWireBuffer b = encode_authenticated(msg, cfg.robots, key);
  const Decoded d = decode_authenticated(b.data(), b.size(), cfg, key);
  ASSERT_TRUE(d.ok()) << to_string(d.error);
  EXPECT_EQ(d.message, msg);
}

TEST_F(Authenticated, EveryBitFlipFailsTheTag) {
  const AuthWireBuffer b = encode_authenticated(msg, cfg.robots, key);
  for (std::size_t i = 0; i < b.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      AuthWireBuffer f = b;
      f[i] = static_cast<std::uint8_t>(f[i] ^ (1u << bit));
      EXPECT_EQ(decode_authenticated(f.data(), f.size(), cfg, key).error, DecodeError::bad_tag) << i << ":" << bit;
    }
}

TEST_F(Authenticated, ForgeryWithoutTheKeyFails) {
  TeamKey other = key;
  other.bytes[0] ^= 1;
  // A stranger computes a perfect frame and a tag with its own key, or re-seals a valid CRC.
  const AuthWireBuffer forged = encode_authenticated(msg, cfg.robots, other);
  EXPECT_EQ(decode_authenticated(forged.data(), forged.size(), cfg, key).error, DecodeError::bad_tag);
  // Plain frames are not accepted where authenticated ones are expected.
  const WireBuffer plain = encode(msg, cfg.robots);
  EXPECT_EQ(decode_authenticated(plain.data(), plain.size(), cfg, key).error, DecodeError::truncated);
  const AuthWireBuffer b = encode_authenticated(msg, cfg.robots, key);
  EXPECT_EQ(decode_authenticated(b.data(), b.size() - 1, cfg, key).error, DecodeError::truncated);
}

TEST_F(Authenticated, AValidTagDoesNotExcuseABadFrame) {
  Message bad = msg;
  bad.team = 9;  // a teammate holding the key, but wrong team id: still refused by the decoder
  const AuthWireBuffer b = encode_authenticated(bad, cfg.robots, key);
  EXPECT_EQ(decode_authenticated(b.data(), b.size(), cfg, key).error, DecodeError::wrong_team);
}

TEST(Roster, RefusesEarlierIncarnationsOfASender) {
  Roster roster(4);
  Message m;
  m.from = 2;
  m.sender_incarnation = 3;
  EXPECT_EQ(roster.admit(m), RosterVerdict::admitted);
  m.sender_incarnation = 2;
  EXPECT_EQ(roster.admit(m), RosterVerdict::old_incarnation);
  m.sender_incarnation = 3;
  EXPECT_EQ(roster.admit(m), RosterVerdict::admitted);
  m.sender_incarnation = 4;
  EXPECT_EQ(roster.admit(m), RosterVerdict::admitted);
  EXPECT_EQ(roster.newest(2), 4);
  m.from = 7;
  EXPECT_EQ(roster.admit(m), RosterVerdict::not_on_roster);
}

}  // namespace
}  // namespace roleswap::testing
