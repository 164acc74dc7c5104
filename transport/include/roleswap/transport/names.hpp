// Where roleswap lives on DDS: the configuration every participant is created with, topic names,
// and the per-team partition.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace roleswap::transport {

/// The loopback configuration (127.0.0.1, no multicast, unicast discovery): the default of every
/// roleswap program, test and benchmark. Identical to config/cyclonedds-loopback.xml.
std::string loopback_config();

/// The configuration to hand to dds_create_domain: `spec` when given (an XML string starting with
/// '<', or a file path, optionally prefixed with file://, whose content is read), else
/// loopback_config(). Throws std::runtime_error for an unreadable file.
std::string resolve_config(const std::string& spec);

/// The base configuration (resolve_config(base)) followed by every fragment of `extra` (each an XML
/// string or a file), for settings added to the base rather than replacing it (tracing, DDS
/// Security): Cyclone applies comma-separated fragments in order.
std::string compose_config(const std::string& base, const std::vector<std::string>& extra);

/// One DDS partition per team: two teams on one domain never match each other's readers.
std::string team_partition(std::uint16_t team);
/// Protocol samples travel in partitions named after their sender, so that DDS Security's per-robot
/// grants bind a sample to the certificate of the robot that may publish there (docs/security.md):
/// a robot's broadcasts go to its sender partition, messages addressed to one teammate alone
/// (replies, resends) to the direct partition of that pair, which only the receiver subscribes to.
/// A receiver reads each teammate through its own reader and refuses a sample whose `from` is not
/// the partition's owner.
std::string sender_partition(std::uint16_t team, std::uint8_t from);
std::string direct_partition(std::uint16_t team, std::uint8_t from, std::uint8_t to);
/// Every direct partition of `from` (a pattern, for permissions.xml grants).
std::string direct_partition_pattern(std::uint16_t team, std::uint8_t from);

inline constexpr const char* kProtocolTopic = "roleswap_protocol";
inline constexpr const char* kRoleTopic = "roleswap_roles";
inline constexpr const char* kPositionTopic = "roleswap_position";
inline constexpr const char* kHaveBallTopic = "roleswap_have_ball";
inline constexpr const char* kGoalieTopic = "roleswap_goalie";
inline constexpr const char* kPingTopic = "roleswap_ping";
inline constexpr const char* kPongTopic = "roleswap_pong";

/// Domain ids above about 230 overflow the UDP port range (7400 + 250 * id + ...).
inline constexpr std::uint32_t kMaxDomainId = 230;

}  // namespace roleswap::transport
