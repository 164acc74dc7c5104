// Team-only communication (docs/security.md), with real processes on loopback: a DDS Security team
// and three kinds of outsider (another CA, no security, a valid certificate without a grant), and
// the HMAC mode against an intruder process. Each test has its own domain id (test_domain(10..15)) and its own
// freshly made credentials in a temporary directory: keys never land in the repository.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "roleswap/transport/process.hpp"
#include "roleswap/transport/security.hpp"
#include "roleswap/transport/team.hpp"
#include "process_fixture.hpp"
#include "test_domain.hpp"

using namespace roleswap;
using namespace roleswap::transport;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

class SecurityTest : public roleswap::transport::testing::ProcessFixture {
 protected:
  SecurityTest() : ProcessFixture("roleswap-security") {}

  std::string make_keys(int team, const std::string& name) {
    const std::string out = path(name);
    const std::string cmd = std::string("'") + ROLESWAP_ROBOT_PATH + "' keys --team " + std::to_string(team) +
                            " --robots 4 --out '" + out + "' >/dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return out;
  }

  ChildProcess robot(int domain, int id, std::vector<std::string> extra, const std::string& name) {
    std::vector<std::string> args = {ROLESWAP_ROBOT_PATH, "--domain", std::to_string(domain), "--team", "1",
                                     "--id", std::to_string(id), "--robots", "4", "--json", path(name + ".json")};
    args.insert(args.end(), extra.begin(), extra.end());
    return spawn(args, name);
  }
  ChildProcess monitor(int domain, double seconds, std::vector<std::string> extra) {
    std::vector<std::string> args = {ROLESWAP_MONITOR_PATH, "--domain", std::to_string(domain), "--team", "1",
                                     "--robots", "4", "--seconds", std::to_string(seconds), "--json",
                                     path("monitor.json")};
    args.insert(args.end(), extra.begin(), extra.end());
    return spawn(args, "monitor");
  }
  static std::vector<std::string> team_args(int id, std::vector<std::string> more) {
    std::vector<std::string> a = {"--initiate-every", std::to_string(150 + 23 * id), "--seconds", "6",
                                  "--initiate-for", "4"};
    a.insert(a.end(), more.begin(), more.end());
    return a;
  }

  // Runs a secure team of four (and a secure monitor) beside `outsider`, and checks that the team
  // swapped, nothing was rejected, no role was ever held twice and the outsider matched nobody.
  void expect_team_unaffected(int domain, const std::string& keys, std::vector<std::string> outsider_args,
                              bool outsider_may_fail_to_start) {
    auto mon = monitor(domain, 7.5, {"--secure", keys});
    std::vector<ChildProcess> team;
    for (int id = 0; id < 4; ++id) team.push_back(robot(domain, id, team_args(id, {"--secure", keys}), "r" + std::to_string(id)));
    std::vector<std::string> oa = {"--initiate-every", "100", "--seconds", "5", "--wait-peers-ms", "1500"};
    oa.insert(oa.end(), outsider_args.begin(), outsider_args.end());
    auto outsider = robot(domain, 1, oa, "outsider");
    for (auto& r : team) EXPECT_EQ(r.wait(30s), 0);
    EXPECT_EQ(mon.wait(30s), 0);
    const int outsider_rc = outsider.wait(30s);

    std::uint64_t committed = 0;
    std::set<int> roles;
    for (int id = 0; id < 4; ++id) {
      const json r = report("r" + std::to_string(id));
      ASSERT_FALSE(r.is_null());
      committed += r["swaps"]["committed"].get<std::uint64_t>();
      EXPECT_TRUE(r["messages"]["rejected"].empty()) << r["messages"]["rejected"];
      EXPECT_FALSE(r["startup_ms"].is_null()) << "robot " << id << " did not match its team";
      if (!r["role"].is_null()) {
        EXPECT_TRUE(roles.insert(r["role"].get<int>()).second);
      }
    }
    EXPECT_GE(committed, 4u);
    const json m = report("monitor");
    ASSERT_FALSE(m.is_null());
    EXPECT_EQ(m["conflicts"].get<int>(), 0);

    const json o = report("outsider");
    if (outsider_may_fail_to_start && o.is_null()) {
      EXPECT_NE(outsider_rc, 0);  // refused by access control at entity creation
      return;
    }
    EXPECT_EQ(outsider_rc, 0);
    ASSERT_FALSE(o.is_null());
    EXPECT_TRUE(o["startup_ms"].is_null()) << "the outsider matched the team";
    EXPECT_EQ(o["messages"]["received"].get<int>(), 0) << "the outsider received team traffic";
    EXPECT_EQ(o["swaps"]["committed"].get<int>(), 0);
  }
};

}  // namespace

TEST_F(SecurityTest, ConfigurationNamesEveryFileAndMissingFilesAreReported) {
  const std::string keys = make_keys(1, "keys");
  const std::string xml = security_config(keys, robot_identity(2));
  for (const char* part : {"robot2/cert.pem", "robot2/key.pem", "robot2/permissions.p7s", "identity_ca.pem",
                           "permissions_ca.pem", "governance.p7s", "dds_security_auth", "dds_security_ac",
                           "dds_security_crypto"})
    EXPECT_NE(xml.find(part), std::string::npos) << part;
  EXPECT_THROW(security_config(keys, "robot9"), std::runtime_error);
  EXPECT_NO_THROW(security_config(keys, "monitor"));
  EXPECT_THROW(load_team_key(keys + "/governance.p7s"), std::runtime_error);
  EXPECT_NO_THROW(load_team_key(keys + "/team.key"));
  // The governance document asks for what docs/security.md promises.
  std::ifstream g(keys + "/governance.p7s");
  const std::string gov((std::istreambuf_iterator<char>(g)), std::istreambuf_iterator<char>());
  for (const char* want : {"<allow_unauthenticated_participants>false", "<enable_join_access_control>true",
                           "<discovery_protection_kind>ENCRYPT", "<data_protection_kind>ENCRYPT"})
    EXPECT_NE(gov.find(want), std::string::npos) << want;
  // A bad --secure directory is a clear usage error, before DDS starts.
  ChildProcess bad({ROLESWAP_ROBOT_PATH, "--id", "0", "--secure", path("nowhere")}, path("bad.log"));
  EXPECT_EQ(bad.wait(10s), 2);
}

TEST_F(SecurityTest, KeysSubcommandMakesVerifiableCredentialsAndRefusesBadArguments) {
  const std::string keys = make_keys(7, "keys");
  namespace fs = std::filesystem;
  // Every certificate chains to the identity CA, every document verifies against the permissions CA
  // (the checks Cyclone's plugins make), with the subjects the grants name.
  for (const std::string who : {"robot0", "robot1", "robot2", "robot3", "monitor"}) {
    const std::string d = keys + "/" + who;
    const std::string verify = "openssl verify -CAfile '" + keys + "/identity_ca.pem' '" + d + "/cert.pem' >/dev/null";
    EXPECT_EQ(std::system(verify.c_str()), 0) << verify;
    const std::string smime = "openssl smime -verify -text -in '" + d + "/permissions.p7s' -CAfile '" + keys +
                              "/permissions_ca.pem' -out '" + d + "/verified.xml' 2>/dev/null";
    EXPECT_EQ(std::system(smime.c_str()), 0) << smime;
    std::ifstream a(d + "/verified.xml"), b(d + "/permissions.xml");
    std::string va((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
    std::erase(va, '\r');  // S/MIME text is signed in canonical CRLF form
    const std::string vb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
    EXPECT_EQ(va, vb) << who << ": the signed text is the grant";
    const std::string want = "CN=roleswap team 7 " + (who == "monitor" ? std::string("monitor") : "robot " + who.substr(5));
    EXPECT_NE(vb.find("<subject_name>" + want + ",OU=team 7,O=roleswap</subject_name>"), std::string::npos) << vb;
    const std::string subject = "openssl x509 -noout -subject -nameopt RFC2253 -in '" + d + "/cert.pem' | grep -q '" +
                                want + ",OU=team 7,O=roleswap'";
    EXPECT_EQ(std::system(subject.c_str()), 0) << subject;
    EXPECT_EQ(fs::status(d + "/key.pem").permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
  }
  const std::string gov = "openssl smime -verify -text -in '" + keys + "/governance.p7s' -CAfile '" + keys +
                          "/permissions_ca.pem' -out /dev/null 2>/dev/null";
  EXPECT_EQ(std::system(gov.c_str()), 0);
  // A certificate of another team's CA does not verify against ours.
  const std::string other = make_keys(7, "other");
  const std::string cross = "openssl verify -CAfile '" + keys + "/identity_ca.pem' '" + other +
                            "/robot1/cert.pem' >/dev/null 2>&1";
  EXPECT_NE(std::system(cross.c_str()), 0);
  EXPECT_EQ(fs::file_size(keys + "/team.key"), 32u);
  EXPECT_EQ(fs::status(keys + "/team.key").permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
  for (const char* ca : {"/ca/identity_ca_key.pem", "/ca/permissions_ca_key.pem"})
    EXPECT_EQ(fs::status(keys + ca).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);

  // An existing directory is never overwritten without --force; bad arguments exit 2.
  const auto run = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {ROLESWAP_ROBOT_PATH, "keys"});
    ChildProcess p(args, path("keys.log"));
    return p.wait(30s);
  };
  const auto before = fs::last_write_time(keys + "/robot0/cert.pem");
  EXPECT_EQ(run({"--team", "7", "--robots", "4", "--out", keys}), 2);
  EXPECT_EQ(fs::last_write_time(keys + "/robot0/cert.pem"), before);
  EXPECT_EQ(run({"--team", "7", "--robots", "4", "--out", keys, "--force"}), 0);
  EXPECT_NE(fs::last_write_time(keys + "/robot0/cert.pem"), before);
  EXPECT_EQ(run({"--team", "0", "--robots", "4", "--out", path("k0")}), 2);
  EXPECT_EQ(run({"--team", "1", "--robots", "17", "--out", path("k1")}), 2);
  EXPECT_EQ(run({"--team", "1", "--robots", "4"}), 2);
  EXPECT_EQ(run({"--team", "x", "--robots", "4", "--out", path("k2")}), 2);
  EXPECT_EQ(run({"--team", "1", "--robots", "4", "--out", path("k3"), "--days", "0"}), 2);
  EXPECT_FALSE(fs::exists(path("k0")) || fs::exists(path("k1")) || fs::exists(path("k2")) || fs::exists(path("k3")));
  // The script is a wrapper around the subcommand.
  const std::string script = std::string("ROLESWAP_ROBOT='") + ROLESWAP_ROBOT_PATH + "' sh '" + ROLESWAP_KEYS_SCRIPT +
                             "' --team 2 --robots 2 --out '" + path("script") + "' >/dev/null";
  EXPECT_EQ(std::system(script.c_str()), 0);
  EXPECT_TRUE(fs::exists(path("script") + "/robot1/permissions.p7s"));
}

TEST_F(SecurityTest, SecureTeamSwapsAndTheSecureMonitorSeesNoConflict) {
  const std::string keys = make_keys(1, "keys");
  auto mon = monitor(test_domain(10), 7.5, {"--secure", keys});
  std::vector<ChildProcess> team;
  for (int id = 0; id < 4; ++id) team.push_back(robot(test_domain(10), id, team_args(id, {"--secure", keys}), "r" + std::to_string(id)));
  for (auto& r : team) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon.wait(30s), 0);
  std::uint64_t committed = 0;
  for (int id = 0; id < 4; ++id) {
    const json r = report("r" + std::to_string(id));
    ASSERT_FALSE(r.is_null());
    committed += r["swaps"]["committed"].get<std::uint64_t>();
    EXPECT_TRUE(r["messages"]["rejected"].empty()) << r["messages"]["rejected"];
  }
  EXPECT_GE(committed, 4u);
  const json m = report("monitor");
  ASSERT_FALSE(m.is_null());
  EXPECT_EQ(m["conflicts"].get<int>(), 0);
  EXPECT_GT(m["announcements"].get<int>(), 0) << m.dump();
}

TEST_F(SecurityTest, ParticipantWithAnotherTeamsCertificateIsNeverMatched) {
  const std::string keys = make_keys(1, "keys");
  const std::string foreign = make_keys(1, "foreign");  // same team number, another pair of CAs
  expect_team_unaffected(test_domain(11), keys, {"--secure", foreign}, false);
}

TEST_F(SecurityTest, ParticipantWithoutSecurityIsNeverMatched) {
  const std::string keys = make_keys(1, "keys");
  expect_team_unaffected(test_domain(12), keys, {}, false);
}

TEST_F(SecurityTest, ValidCertificateWithoutAGrantIsNeverMatched) {
  const std::string keys = make_keys(1, "keys");
  // A copy of the team's credentials whose robot 1 has a correctly signed grant for another team's
  // partitions only: authenticated by the team's CA, but allowed nothing on team 1.
  const std::string nogrant = path("nogrant");
  std::filesystem::copy(keys, nogrant, std::filesystem::copy_options::recursive);
  const std::string cmd = "sed -i 's/roleswap\\.team\\.1/roleswap.team.99/g' '" + nogrant +
                          "/robot1/permissions.xml' && openssl smime -sign -text -in '" + nogrant +
                          "/robot1/permissions.xml' -out '" + nogrant + "/robot1/permissions.p7s' -signer '" +
                          keys + "/permissions_ca.pem' -inkey '" + keys + "/ca/permissions_ca_key.pem'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  expect_team_unaffected(test_domain(13), keys, {"--secure", nogrant}, true);
}

TEST_F(SecurityTest, TeammateCredentialsCannotSpeakForAnotherRobot) {
  // Robot 1's genuine credentials in the hands of an impersonator claiming to be robot 2, beside
  // the whole secure team (robot 1 included).
  const std::string keys = make_keys(1, "keys");
  const int domain = test_domain(15);
  auto mon = monitor(domain, 7.5, {"--secure", keys});
  std::vector<ChildProcess> team;
  for (int id = 0; id < 4; ++id) team.push_back(robot(domain, id, team_args(id, {"--secure", keys}), "r" + std::to_string(id)));
  ChildProcess imp({ROLESWAP_IMPERSONATOR_PATH, "--domain", std::to_string(domain), "--team", "1", "--robots", "4",
                    "--as", "1", "--claim", "2", "--count", "20", "--secure", keys, "--json", path("imp.json")},
                   path("imp.log"));
  EXPECT_EQ(imp.wait(30s), 0);
  for (auto& r : team) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon.wait(30s), 0);

  const json i = report("imp");
  ASSERT_FALSE(i.is_null());
  // 1. Access control refuses every writer in robot 2's partitions (its sender partition and its
  //    direct partitions to 0, 1, 3): robot 1's grant does not cover them.
  EXPECT_EQ(i["refused"].size(), i["foreign_partitions"].get<std::size_t>()) << i.dump();
  EXPECT_TRUE(i["created"].empty()) << i.dump();
  ASSERT_TRUE(i["matched"].get<bool>()) << "the impersonator's own (granted) writers never matched";
  // 2. What it sent in its own partitions claiming robot 2's id: every sample refused and counted.
  std::uint64_t committed = 0, refused = 0;
  for (int id = 0; id < 4; ++id) {
    const json r = report("r" + std::to_string(id));
    ASSERT_FALSE(r.is_null());
    committed += r["swaps"]["committed"].get<std::uint64_t>();
    const json& rej = r["messages"]["rejected"];
    const auto sent = i["sent"][static_cast<std::size_t>(id)].get<std::uint64_t>();
    EXPECT_EQ(count(rej, "impersonation"), sent) << "robot " << id << ": " << rej;
    for (const auto& [reason, n] : rej.items())
      EXPECT_EQ(reason, "impersonation") << "unexpected rejection " << reason << ": " << n;
    refused += count(rej, "impersonation");
  }
  EXPECT_EQ(refused, 2u * 2u * 20u);  // robots 0 and 3, a broadcast and a direct sample each, 20 times
  EXPECT_GE(committed, 4u);
  const json m = report("monitor");
  ASSERT_FALSE(m.is_null());
  EXPECT_EQ(m["conflicts"].get<int>(), 0);
}

TEST_F(SecurityTest, HmacModeRejectsForgedReplayedTruncatedAndBitFlippedSamples) {
  const std::string keys = make_keys(1, "keys");
  const int domain = test_domain(14);
  auto mon = monitor(domain, 8.5, {});
  std::vector<ChildProcess> team;
  for (int id = 0; id < 4; ++id)
    team.push_back(robot(domain, id,
                         {"--initiate-every", std::to_string(150 + 23 * id), "--seconds", "7", "--initiate-for", "6",
                          "--team-key", keys + "/team.key"},
                         "r" + std::to_string(id)));
  ChildProcess intruder({ROLESWAP_INTRUDER_PATH, "--domain", std::to_string(domain), "--team", "1", "--robots", "4",
                         "--listen", "3", "--per-kind", "25", "--seed", "9", "--json", path("intruder.json")},
                        path("intruder.log"));
  EXPECT_EQ(intruder.wait(30s), 0);
  for (auto& r : team) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon.wait(30s), 0);

  const json sent = report("intruder");
  ASSERT_FALSE(sent.is_null());
  std::uint64_t committed = 0;
  std::uint64_t bad_tag = 0, truncated = 0, sent_bad_tag = 0, sent_truncated = 0, refused = 0, replayed = 0;
  for (int id = 0; id < 4; ++id) {
    const json r = report("r" + std::to_string(id));
    ASSERT_FALSE(r.is_null());
    EXPECT_TRUE(r["hmac"].get<bool>());
    committed += r["swaps"]["committed"].get<std::uint64_t>();
    const json& rej = r["messages"]["rejected"];
    const auto to_me = [&](const char* kind) {
      return sent.contains(kind) ? sent[kind][static_cast<std::size_t>(id)].get<std::uint64_t>() : 0;
    };
    // Every forged, bit-flipped and tag-flipped sample fails its tag and every truncated one is
    // short; no genuine one ever fails: the counters are exactly what the intruder sent this robot.
    const std::uint64_t want_bad_tag = to_me("forged") + to_me("bit_flipped") + to_me("tag_flipped");
    EXPECT_EQ(count(rej, "bad-tag"), want_bad_tag) << rej;
    EXPECT_EQ(count(rej, "truncated"), to_me("truncated")) << rej;
    for (const auto& [reason, n] : rej.items())
      EXPECT_TRUE(reason == "bad-tag" || reason == "truncated") << "unexpected rejection " << reason << ": " << n;
    bad_tag += count(rej, "bad-tag");
    truncated += count(rej, "truncated");
    sent_bad_tag += want_bad_tag;
    sent_truncated += to_me("truncated");
    for (const auto& [reason, n] : r["messages"]["refused"].items()) refused += n.get<std::uint64_t>();
    replayed += to_me("replayed");
  }
  EXPECT_GT(sent_bad_tag, 0u);
  EXPECT_GT(sent_truncated, 0u);
  EXPECT_EQ(bad_tag, sent_bad_tag);
  EXPECT_EQ(truncated, sent_truncated);
  EXPECT_GE(committed, 4u);
  // Replays (of attempts long finished) carry valid tags: the protocol's attempt numbers refuse them,
  // counted by the core under `refused` (with the few refusals of ordinary traffic), and nothing
  // they said was acted upon: no role was ever held twice.
  EXPECT_GT(replayed, 0u);
  EXPECT_GE(refused * 10, replayed * 9) << refused << " refusals for " << replayed << " replays";
  const json m = report("monitor");
  ASSERT_FALSE(m.is_null());
  EXPECT_EQ(m["conflicts"].get<int>(), 0);
}

namespace {
TeamConfig four() { return paper_team(1, 4, Variant::hardened); }
Message lock_from_0() {
  Message m{};
  m.type = MsgType::lock;
  m.team = 1;
  m.from = 0;
  m.attempt = Attempt{7, 0, 0};
  return m;
}
}  // namespace

TEST(HmacSamples, EveryReceiverVerifiesItsOwnTagAndAlterationsAreRefused) {
  TeamKey key;
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i * 7 + 1);
  const TeamConfig cfg = four();
  const Message m = lock_from_0();
  const std::uint16_t mask = 0b1110;
  ProtocolSample s = to_sample(m, mask, 4);
  SampleTags tags = make_tags(m, mask, 4, key);
  ASSERT_EQ(tags.size, 3 * kTagSize);
  attach_tags(s, tags);
  // The core's config check is not the point here: only the sample-level decision is compared.
  const auto plain = [&](RobotId r) {
    ProtocolSample p = s;
    p.auth._length = 0;
    return from_sample(p, cfg, r);
  };
  for (RobotId r = 1; r < 4; ++r) {
    const Decoded d = from_authenticated_sample(s, cfg, r, key);
    EXPECT_EQ(d.error, plain(r).error) << int(r);
  }
  for (RobotId r = 1; r < 4; ++r) EXPECT_TRUE(from_authenticated_sample(s, cfg, r, key).ok()) << int(r);

  TeamKey other = key;
  other.bytes[0] ^= 1;
  EXPECT_EQ(from_authenticated_sample(s, cfg, 1, other).error, DecodeError::bad_tag);
  ProtocolSample flipped = s;
  flipped.attempt_seq ^= 0x100;
  EXPECT_EQ(from_authenticated_sample(flipped, cfg, 2, key).error, DecodeError::bad_tag);
  ProtocolSample narrowed = s;  // drop robot 1 from the receivers: robot 2's tag is now read at the wrong rank
  narrowed.to_mask = 0b1100;
  narrowed.auth._length = 2 * kTagSize;
  EXPECT_EQ(from_authenticated_sample(narrowed, cfg, 2, key).error, DecodeError::bad_tag);
  ProtocolSample cut = s;
  cut.auth._length = 3 * kTagSize - 1;
  EXPECT_EQ(from_authenticated_sample(cut, cfg, 1, key).error, DecodeError::truncated);
  ProtocolSample none = s;
  none.auth._length = 0;
  EXPECT_EQ(from_authenticated_sample(none, cfg, 1, key).error, DecodeError::truncated);
  std::uint8_t longer[64] = {};
  ProtocolSample extra = s;
  extra.auth._buffer = longer;
  extra.auth._length = 4 * kTagSize;
  EXPECT_EQ(from_authenticated_sample(extra, cfg, 1, key).error, DecodeError::oversized);
  // Without the HMAC mode, a tagged sample is refused (the field is reserved).
  EXPECT_FALSE(from_sample(s, cfg, 1).ok());
}
