#include "roleswap/transport/security.hpp"

#include <bit>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <vector>

#ifndef ROLESWAP_DDS_SECURITY_PLUGIN_DIR
#define ROLESWAP_DDS_SECURITY_PLUGIN_DIR ""
#endif

namespace roleswap::transport {

std::string security_plugin_dir() { return ROLESWAP_DDS_SECURITY_PLUGIN_DIR; }

std::string robot_identity(RobotId r) { return "robot" + std::to_string(r); }

namespace {
std::string existing_file(const std::filesystem::path& p) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec))
    throw std::runtime_error("DDS Security: missing file '" + p.string() +
                             "' (make it with roleswap-robot keys)");
  return "file:" + std::filesystem::absolute(p).string();
}
std::string plugin(const char* name) {
  const std::string dir = security_plugin_dir();
  return dir.empty() ? std::string(name) : dir + "/lib" + name + ".so";
}
}  // namespace

std::string security_config(const std::filesystem::path& team_dir, const std::string& identity) {
  const auto id = team_dir / identity;
  const std::string identity_ca = existing_file(team_dir / "identity_ca.pem");
  const std::string permissions_ca = existing_file(team_dir / "permissions_ca.pem");
  const std::string governance = existing_file(team_dir / "governance.p7s");
  const std::string cert = existing_file(id / "cert.pem");
  const std::string key = existing_file(id / "key.pem");
  const std::string permissions = existing_file(id / "permissions.p7s");
  return "<CycloneDDS><Domain Id=\"any\"><Security>"
         "<Authentication>"
         "<Library path=\"" + plugin("dds_security_auth") +
         "\" initFunction=\"init_authentication\" finalizeFunction=\"finalize_authentication\"/>"
         "<IdentityCertificate>" + cert + "</IdentityCertificate>"
         "<IdentityCA>" + identity_ca + "</IdentityCA>"
         "<PrivateKey>" + key + "</PrivateKey>"
         "</Authentication>"
         "<AccessControl>"
         "<Library path=\"" + plugin("dds_security_ac") +
         "\" initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\"/>"
         "<PermissionsCA>" + permissions_ca + "</PermissionsCA>"
         "<Governance>" + governance + "</Governance>"
         "<Permissions>" + permissions + "</Permissions>"
         "</AccessControl>"
         "<Cryptographic>"
         "<Library path=\"" + plugin("dds_security_crypto") +
         "\" initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\"/>"
         "</Cryptographic>"
         "</Security></Domain></CycloneDDS>";
}

TeamKey load_team_key(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read team key '" + path.string() + "'");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  TeamKey k;
  if (bytes.size() != k.bytes.size())
    throw std::runtime_error("team key '" + path.string() + "' must hold exactly 32 bytes (it has " +
                             std::to_string(bytes.size()) + ")");
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(bytes[i]);
  return k;
}

SampleTags make_tags(const Message& m, std::uint16_t to_mask, std::uint8_t robots, const TeamKey& key) {
  SampleTags t;
  Message copy = m;
  for (RobotId r = 0; r < kMaxRobots && t.size < sizeof t.bytes; ++r) {
    if (!(to_mask & robot_bit(r))) continue;
    copy.to = r;
    const AuthWireBuffer frame = encode_authenticated(copy, robots, key);
    for (std::size_t i = 0; i < kTagSize; ++i) t.bytes[t.size + i] = frame[kWireSize + i];
    t.size += static_cast<std::uint32_t>(kTagSize);
  }
  return t;
}

void attach_tags(ProtocolSample& s, SampleTags& tags) {
  s.auth._buffer = tags.bytes;
  s.auth._length = tags.size;
  s.auth._maximum = tags.size;
  s.auth._release = false;
}

Decoded from_authenticated_sample(const ProtocolSample& s, const TeamConfig& cfg, RobotId self, const TeamKey& key) {
  const std::size_t receivers = static_cast<std::size_t>(std::popcount(s.to_mask));
  const std::size_t want = receivers * kTagSize;
  if (s.auth._length < want || s.auth._buffer == nullptr) return {DecodeError::truncated, {}};
  if (s.auth._length > want || receivers > kMaxTagsPerSample) return {DecodeError::oversized, {}};
  ProtocolSample plain = s;
  plain.auth._length = 0;
  plain.auth._buffer = nullptr;
  const Decoded d = from_sample(plain, cfg, self);
  if (!d.ok()) return d;
  // The receiver's own tag: its rank among the receivers.
  const auto rank = static_cast<std::size_t>(std::popcount(static_cast<unsigned>(s.to_mask & (robot_bit(self) - 1u))));
  const WireBuffer frame = encode(d.message, s.robots);
  AuthWireBuffer buf{};
  for (std::size_t i = 0; i < kWireSize; ++i) buf[i] = frame[i];
  for (std::size_t i = 0; i < kTagSize; ++i) buf[kWireSize + i] = s.auth._buffer[rank * kTagSize + i];
  return decode_authenticated(buf.data(), buf.size(), cfg, key);
}

}  // namespace roleswap::transport
