// `roleswap-robot keys`: every credential a team needs for DDS Security and for the HMAC mode,
// made with OpenSSL's C API (docs/security.md, "Making keys"). The same artefacts as
// the shell script of the previous version (now a wrapper), so that nobody writes certificates by hand.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace roleswap::transport {

struct TeamKeysOptions {
  std::uint16_t team = 1;        ///< 1..65535
  std::uint8_t robots = 4;       ///< 2..16
  std::filesystem::path out;     ///< must not exist unless `force`
  int days = 3650;               ///< validity of certificates and grants
  bool force = false;            ///< write into an existing directory (overwriting its files)
};

/// A usage error (bad option value, existing directory without --force): exit code 2.
class KeysUsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Writes, under `o.out`:
///   identity_ca.pem, permissions_ca.pem          the team's two CAs (self-signed, EC P-256)
///   ca/identity_ca_key.pem, ca/permissions_ca_key.pem   their private keys (keep offline)
///   governance.xml, governance.p7s               the domain rules, S/MIME-signed by the permissions CA
///   robot<R>/{cert.pem,key.pem,permissions.xml,permissions.p7s}   one identity and grant per robot
///   monitor/{cert.pem,key.pem,permissions.xml,permissions.p7s}    a subscribe-only identity
///   sim/{...}                                    the simulator's DDS mode (every sender partition)
///   team.key                                     32 random bytes (HMAC mode, --team-key)
/// Private keys and team.key are created 0600. Throws KeysUsageError for bad options and
/// std::runtime_error (with OpenSSL's reason) for anything else.
void make_team_keys(const TeamKeysOptions& o);

/// Identities besides the robots' (robot ids are 0..15).
inline constexpr int kMonitor = -1;    ///< DIR/monitor: subscribes to the team partition only
inline constexpr int kSimulator = -2;  ///< DIR/sim: the simulator's DDS mode, every sender partition

/// The grant of robot `r` (or kMonitor, kSimulator) as permissions.xml text, valid between the two
/// ISO-8601 UTC times. Exposed for the tests.
std::string permissions_xml(std::uint16_t team, int robot, std::uint8_t robots, const std::string& not_before,
                            const std::string& not_after);
/// The team's governance.xml text.
std::string governance_xml();
/// The certificate subject of robot `r` (or kMonitor, kSimulator), as permissions.xml names it.
std::string subject_name(std::uint16_t team, int robot);

/// `roleswap-robot keys --team T --robots N --out DIR [--days D] [--force]`: returns the exit code
/// (0 done, 1 failure, 2 bad arguments).
int keys_main(int argc, char** argv);

}  // namespace roleswap::transport
