#include "roleswap/transport/names.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace roleswap::transport {

std::string loopback_config() {
  // Keep in sync with config/cyclonedds-loopback.xml (a test checks they agree).
  return "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/>"
         "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
         "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>"
         "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";
}

std::string resolve_config(const std::string& spec) {
  if (spec.empty()) return loopback_config();
  const auto first = spec.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && spec[first] == '<') return spec;
  std::string path = spec;
  if (path.rfind("file://", 0) == 0) path = path.substr(7);
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read DDS configuration file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  std::string xml = text.str();
  // Drop an XML declaration: the configuration string is a fragment, not a document.
  if (xml.rfind("<?xml", 0) == 0) {
    const auto end = xml.find("?>");
    if (end != std::string::npos) xml = xml.substr(end + 2);
  }
  if (xml.find("<CycloneDDS") == std::string::npos)
    throw std::runtime_error("'" + path + "' is not a Cyclone DDS configuration (no <CycloneDDS> element)");
  return xml;
}

std::string compose_config(const std::string& base, const std::vector<std::string>& extra) {
  std::string out = resolve_config(base);
  for (const auto& e : extra) {
    if (e.empty()) continue;
    out += ",";
    out += resolve_config(e);
  }
  return out;
}

std::string team_partition(std::uint16_t team) { return "roleswap.team." + std::to_string(team); }

std::string sender_partition(std::uint16_t team, std::uint8_t from) {
  return team_partition(team) + ".from." + std::to_string(from);
}

std::string direct_partition(std::uint16_t team, std::uint8_t from, std::uint8_t to) {
  return sender_partition(team, from) + ".to." + std::to_string(to);
}

std::string direct_partition_pattern(std::uint16_t team, std::uint8_t from) {
  return sender_partition(team, from) + ".to.*";
}

}  // namespace roleswap::transport
