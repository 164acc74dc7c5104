#include "roleswap/transport/keys.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <iostream>
#include <memory>
#include <vector>

#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/security.hpp"

namespace roleswap::transport {

namespace {

// OpenSSL objects with their free functions.
struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(X509_NAME* p) const { X509_NAME_free(p); }
  void operator()(BIO* p) const { BIO_free(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(BIGNUM* p) const { BN_free(p); }
  void operator()(X509_EXTENSION* p) const { X509_EXTENSION_free(p); }
};
template <class T>
using Owned = std::unique_ptr<T, Free>;

[[noreturn]] void fail(const std::string& what) {
  std::string why;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    why += why.empty() ? ": " : "; ";
    why += buf;
  }
  throw std::runtime_error("keys: " + what + why);
}
template <class T>
T* must(T* p, const std::string& what) {
  if (!p) fail(what);
  return p;
}
void must(int ok, const std::string& what) {
  if (ok <= 0) fail(what);
}

// Writes `bytes` to `path` with `mode` (created or truncated), mode applied even on an existing file.
void write_file(const std::filesystem::path& path, const void* bytes, std::size_t size, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
  if (fd < 0) throw std::runtime_error("keys: cannot create " + path.string() + ": " + std::strerror(errno));
  const bool ok = ::fchmod(fd, mode) == 0 && ::write(fd, bytes, size) == static_cast<ssize_t>(size);
  const int saved = errno;
  ::close(fd);
  if (!ok) throw std::runtime_error("keys: cannot write " + path.string() + ": " + std::strerror(saved));
}
void write_file(const std::filesystem::path& path, const std::string& text, mode_t mode = 0644) {
  write_file(path, text.data(), text.size(), mode);
}
// The content of a memory BIO as a string.
std::string bio_text(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

Owned<EVP_PKEY> new_p256_key() { return Owned<EVP_PKEY>(must(EVP_EC_gen("P-256"), "EC P-256 key generation")); }

void write_key(const std::filesystem::path& path, EVP_PKEY* key) {
  Owned<BIO> b(must(BIO_new(BIO_s_mem()), "BIO_new"));
  // Unencrypted PKCS#8, as `openssl genpkey` writes it; readable only by the owner.
  must(PEM_write_bio_PrivateKey(b.get(), key, nullptr, nullptr, 0, nullptr, nullptr), "writing a private key");
  write_file(path, bio_text(b.get()), 0600);
}
void write_cert(const std::filesystem::path& path, X509* cert) {
  Owned<BIO> b(must(BIO_new(BIO_s_mem()), "BIO_new"));
  must(PEM_write_bio_X509(b.get(), cert), "writing a certificate");
  write_file(path, bio_text(b.get()));
}

// /O=roleswap/OU=team T/CN=cn, in that order (permissions.xml names it "CN=..,OU=..,O=..").
Owned<X509_NAME> make_name(std::uint16_t team, const std::string& cn) {
  Owned<X509_NAME> n(must(X509_NAME_new(), "X509_NAME_new"));
  const std::string ou = "team " + std::to_string(team);
  for (const auto& [field, value] : {std::pair<const char*, std::string>{"O", "roleswap"}, {"OU", ou}, {"CN", cn}})
    must(X509_NAME_add_entry_by_txt(n.get(), field, MBSTRING_UTF8,
                                    reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1, 0),
         "certificate subject");
  return n;
}

void add_ext(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  Owned<X509_EXTENSION> ext(must(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value), "certificate extension"));
  must(X509_add_ext(cert, ext.get(), -1), "X509_add_ext");
}

// A certificate for `key` named `subject`, signed by `issuer_key` (self-signed when issuer is null).
Owned<X509> make_cert(EVP_PKEY* key, X509_NAME* subject, X509* issuer, EVP_PKEY* issuer_key, int days, bool ca) {
  Owned<X509> c(must(X509_new(), "X509_new"));
  must(X509_set_version(c.get(), 2), "X509_set_version");  // v3
  unsigned char serial[8];
  must(RAND_bytes(serial, sizeof serial), "RAND_bytes");
  serial[0] &= 0x7F;  // positive
  Owned<BIGNUM> bn(must(BN_bin2bn(serial, sizeof serial, nullptr), "BN_bin2bn"));
  must(BN_to_ASN1_INTEGER(bn.get(), X509_get_serialNumber(c.get())) != nullptr, "serial number");
  must(X509_gmtime_adj(X509_getm_notBefore(c.get()), 0) != nullptr, "notBefore");
  must(X509_gmtime_adj(X509_getm_notAfter(c.get()), 86400L * days) != nullptr, "notAfter");
  must(X509_set_subject_name(c.get(), subject), "X509_set_subject_name");
  must(X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : subject), "X509_set_issuer_name");
  must(X509_set_pubkey(c.get(), key), "X509_set_pubkey");
  X509* const signer = issuer ? issuer : c.get();
  if (ca) {
    add_ext(c.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    add_ext(c.get(), signer, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    add_ext(c.get(), signer, NID_basic_constraints, "CA:FALSE");
  }
  add_ext(c.get(), signer, NID_subject_key_identifier, "hash");
  add_ext(c.get(), signer, NID_authority_key_identifier, "keyid:always");
  must(X509_sign(c.get(), issuer_key, EVP_sha256()), "signing a certificate");
  return c;
}

// `openssl smime -sign -text`: a detached S/MIME signature over the document as text/plain.
void write_signed(const std::filesystem::path& path, const std::string& document, X509* signer, EVP_PKEY* key) {
  const int flags = PKCS7_DETACHED | PKCS7_TEXT;
  Owned<BIO> in(must(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())), "BIO_new_mem_buf"));
  Owned<PKCS7> p7(must(PKCS7_sign(signer, key, nullptr, in.get(), flags), "S/MIME signing"));
  // PKCS7_sign consumed the content; a detached message carries it again as its first part.
  Owned<BIO> again(must(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())), "BIO_new_mem_buf"));
  Owned<BIO> out(must(BIO_new(BIO_s_mem()), "BIO_new"));
  must(SMIME_write_PKCS7(out.get(), p7.get(), again.get(), flags), "writing S/MIME");
  write_file(path, bio_text(out.get()));
}

std::string iso_utc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

const char* kDomains = "<domains><id_range><min>0</min><max>229</max></id_range></domains>";

std::string partition_list(const std::vector<std::string>& names) {
  std::string s = "<partitions>";
  for (const auto& n : names) s += "<partition>" + n + "</partition>";
  return s + "</partitions>";
}
std::string topic_list(const std::vector<std::string>& names) {
  std::string s = "<topics>";
  for (const auto& n : names) s += "<topic>" + n + "</topic>";
  return s + "</topics>";
}

}  // namespace

namespace {
std::string common_name(std::uint16_t team, int robot) {
  const std::string t = "roleswap team " + std::to_string(team);
  if (robot == kMonitor) return t + " monitor";
  if (robot == kSimulator) return t + " simulator";
  return t + " robot " + std::to_string(robot);
}
std::string identity_dir(int robot) {
  if (robot == kMonitor) return "monitor";
  if (robot == kSimulator) return kSimIdentity;
  return robot_identity(static_cast<RobotId>(robot));
}
}  // namespace

std::string subject_name(std::uint16_t team, int robot) {
  return "CN=" + common_name(team, robot) + ",OU=team " + std::to_string(team) + ",O=roleswap";
}

std::string governance_xml() {
  return std::string(
             "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
             "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
             "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
             "  <domain_access_rules>\n"
             "    <domain_rule>\n"
             "      ") +
         kDomains +
         "\n"
         "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
         "      <enable_join_access_control>true</enable_join_access_control>\n"
         "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
         "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
         "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
         "      <topic_access_rules>\n"
         "        <topic_rule>\n"
         "          <topic_expression>*</topic_expression>\n"
         "          <enable_discovery_protection>true</enable_discovery_protection>\n"
         "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
         "          <enable_read_access_control>true</enable_read_access_control>\n"
         "          <enable_write_access_control>true</enable_write_access_control>\n"
         "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
         "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
         "        </topic_rule>\n"
         "      </topic_access_rules>\n"
         "    </domain_rule>\n"
         "  </domain_access_rules>\n"
         "</dds>\n";
}

std::string permissions_xml(std::uint16_t team, int robot, std::uint8_t robots, const std::string& not_before,
                            const std::string& not_after) {
  const std::string name = identity_dir(robot);
  std::string rules;
  if (robot >= 0) {
    const auto self = static_cast<std::uint8_t>(robot);
    // Protocol samples (and the benchmark's pings) only in this robot's own sender and direct
    // partitions: a teammate's credentials cannot publish where receivers expect this robot.
    rules += "<publish>" + topic_list({kProtocolTopic, kPingTopic, kPongTopic}) +
             partition_list({sender_partition(team, self), direct_partition_pattern(team, self)}) + "</publish>";
    // Role announcements and the Fig. 3 coordination messages on the team partition.
    rules += "<publish>" + topic_list({kRoleTopic, kPositionTopic, kHaveBallTopic, kGoalieTopic}) +
             partition_list({team_partition(team)}) + "</publish>";
    // Subscribe: the team partition, every teammate's broadcasts and what it addresses to this robot
    // (not what it addresses to other teammates).
    std::vector<std::string> sub = {team_partition(team)};
    for (std::uint8_t s = 0; s < robots; ++s) {
      if (s == self) continue;
      sub.push_back(sender_partition(team, s));
      sub.push_back(direct_partition(team, s, self));
    }
    rules += "<subscribe>" + topic_list({"roleswap_*"}) + partition_list(sub) + "</subscribe>";
  } else if (robot == kSimulator) {
    // The simulator hosts every robot's participant in one process: every sender partition.
    const std::string all = team_partition(team) + ".from.*";
    rules += "<publish>" + topic_list({kProtocolTopic, kPingTopic, kPongTopic}) + partition_list({all}) + "</publish>";
    rules += "<publish>" + topic_list({kRoleTopic, kPositionTopic, kHaveBallTopic, kGoalieTopic}) +
             partition_list({team_partition(team)}) + "</publish>";
    rules += "<subscribe>" + topic_list({"roleswap_*"}) + partition_list({team_partition(team), all}) + "</subscribe>";
  } else {
    rules += "<subscribe>" + topic_list({"roleswap_*"}) + partition_list({team_partition(team)}) + "</subscribe>";
  }
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
         "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
         "  <permissions>\n"
         "    <grant name=\"" + name + "\">\n"
         "      <subject_name>" + subject_name(team, robot) + "</subject_name>\n"
         "      <validity><not_before>" + not_before + "</not_before><not_after>" + not_after + "</not_after></validity>\n"
         "      <allow_rule>\n"
         "        " + kDomains + "\n"
         "        " + rules + "\n"
         "      </allow_rule>\n"
         "      <default>DENY</default>\n"
         "    </grant>\n"
         "  </permissions>\n"
         "</dds>\n";
}

void make_team_keys(const TeamKeysOptions& o) {
  if (o.team < 1) throw KeysUsageError("--team must be 1..65535");
  if (o.robots < 2 || o.robots > 16) throw KeysUsageError("--robots must be 2..16");
  if (o.days < 1 || o.days > 36500) throw KeysUsageError("--days must be 1..36500");
  if (o.out.empty()) throw KeysUsageError("--out DIR is required");
  std::error_code ec;
  if (std::filesystem::exists(o.out, ec) && !o.force)
    throw KeysUsageError("'" + o.out.string() + "' exists: refusing to overwrite it (use --force)");
  if (std::filesystem::exists(o.out, ec) && !std::filesystem::is_directory(o.out, ec))
    throw KeysUsageError("'" + o.out.string() + "' exists and is not a directory");
  std::filesystem::create_directories(o.out / "ca", ec);
  if (ec) throw std::runtime_error("keys: cannot create " + (o.out / "ca").string() + ": " + ec.message());
  std::filesystem::permissions(o.out / "ca", std::filesystem::perms::owner_all, ec);

  // The two CAs.
  struct Ca {
    Owned<EVP_PKEY> key;
    Owned<X509> cert;
  };
  auto make_ca = [&](const char* kind) {
    Ca ca{new_p256_key(), nullptr};
    auto name = make_name(o.team, "roleswap team " + std::to_string(o.team) + " " + kind + " CA");
    ca.cert = make_cert(ca.key.get(), name.get(), nullptr, ca.key.get(), o.days, true);
    write_key(o.out / "ca" / (std::string(kind) + "_ca_key.pem"), ca.key.get());
    write_cert(o.out / (std::string(kind) + "_ca.pem"), ca.cert.get());
    return ca;
  };
  const Ca identity_ca = make_ca("identity");
  const Ca permissions_ca = make_ca("permissions");

  const std::string gov = governance_xml();
  write_file(o.out / "governance.xml", gov);
  write_signed(o.out / "governance.p7s", gov, permissions_ca.cert.get(), permissions_ca.key.get());

  const std::time_t now = std::time(nullptr);
  const std::string not_before = iso_utc(now - 86400);
  const std::string not_after = iso_utc(now + 86400L * o.days);
  auto identity = [&](int robot) {
    const std::filesystem::path d = o.out / identity_dir(robot);
    std::filesystem::create_directories(d);
    auto key = new_p256_key();
    auto name = make_name(o.team, common_name(o.team, robot));
    auto cert = make_cert(key.get(), name.get(), identity_ca.cert.get(), identity_ca.key.get(), o.days, false);
    write_key(d / "key.pem", key.get());
    write_cert(d / "cert.pem", cert.get());
    const std::string perm = permissions_xml(o.team, robot, o.robots, not_before, not_after);
    write_file(d / "permissions.xml", perm);
    write_signed(d / "permissions.p7s", perm, permissions_ca.cert.get(), permissions_ca.key.get());
  };
  for (int r = 0; r < o.robots; ++r) identity(r);
  identity(kMonitor);
  identity(kSimulator);

  unsigned char team_key[32];
  must(RAND_bytes(team_key, sizeof team_key), "RAND_bytes");
  write_file(o.out / "team.key", team_key, sizeof team_key, 0600);
  OPENSSL_cleanse(team_key, sizeof team_key);
}

int keys_main(int argc, char** argv) {
  CLI::App app{"roleswap-robot keys: make every credential of a team (DDS Security CAs, certificates, signed "
               "governance and permissions, HMAC team key)"};
  app.name("roleswap-robot keys");
  int team = 0, robots = 0, days = 3650;
  std::string out;
  bool force = false;
  app.add_option("--team", team, "team id (1..65535)")->required()->check(CLI::Range(1, 65535));
  app.add_option("--robots", robots, "team size (2..16)")->required()->check(CLI::Range(2, 16));
  app.add_option("--out", out, "directory to create (keep it out of the repository)")->required();
  app.add_option("--days", days, "validity of certificates and grants in days")->check(CLI::Range(1, 36500));
  app.add_flag("--force", force, "write into DIR even if it exists (its files are overwritten)");
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  TeamKeysOptions o;
  o.team = static_cast<std::uint16_t>(team);
  o.robots = static_cast<std::uint8_t>(robots);
  o.out = out;
  o.days = days;
  o.force = force;
  try {
    make_team_keys(o);
  } catch (const KeysUsageError& e) {
    return usage_error("roleswap-robot keys", e.what());
  } catch (const std::exception& e) {
    std::cerr << "roleswap-robot " << e.what() << "\n";
    return 1;
  }
  std::cout << "roleswap-robot keys: team " << team << ", " << robots << " robots -> " << out << "\n";
  return 0;
}

}  // namespace roleswap::transport
