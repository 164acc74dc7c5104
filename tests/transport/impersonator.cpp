// roleswap-test-impersonator: a teammate gone bad. It holds robot --as's valid DDS Security
// credentials (certificate, key, signed grant) and tries to make the team act on samples that claim
// to come from robot --claim:
//   1. it asks for writers in --claim's sender and direct partitions: its own access control must
//      refuse them (the grant allows publishing only in --as's partitions);
//   2. it publishes, in its own partitions (where receivers expect --as), well-formed LOCKs whose
//      `from` is --claim: every receiver must refuse them as `impersonation`.
// It writes what it attempted and how many samples it addressed to each robot (--json).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/codec.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/qos.hpp"
#include "roleswap/transport/security.hpp"

using namespace roleswap;
using namespace roleswap::transport;

int main(int argc, char** argv) {
  CLI::App app{"roleswap-test-impersonator: sends as another robot of its own team"};
  int domain = 0, team = 1, robots = 4, as = 1, claim = 2, count = 20;
  std::string secure_dir, json_path = "-";
  double wait_s = 10;
  app.add_option("--domain", domain)->check(CLI::Range(0, 229));
  app.add_option("--team", team)->check(CLI::Range(1, 65535));
  app.add_option("--robots", robots)->check(CLI::Range(2, 16));
  app.add_option("--as", as, "whose credentials it holds")->check(CLI::Range(0, 15));
  app.add_option("--claim", claim, "whom its samples claim to come from")->check(CLI::Range(0, 15));
  app.add_option("--count", count, "forged samples per receiver kind")->check(CLI::Range(1, 1000));
  app.add_option("--secure", secure_dir, "team directory (roleswap-robot keys)")->required();
  app.add_option("--wait", wait_s, "seconds to wait for the team to match")->check(CLI::Range(0.1, 60.0));
  app.add_option("--json", json_path);
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  if (as >= robots || claim >= robots || as == claim)
    return usage_error("roleswap-test-impersonator", "--as and --claim must be two robots of the team");
  const auto t = static_cast<std::uint16_t>(team);
  const auto n = static_cast<std::uint8_t>(robots);
  const auto self = static_cast<RobotId>(as), victim = static_cast<RobotId>(claim);

  std::string config;
  try {
    config = compose_config("", {security_config(secure_dir, robot_identity(self))});
  } catch (const std::exception& e) {
    return usage_error("roleswap-test-impersonator", e.what());
  }
  dds::Participant participant(static_cast<dds_domainid_t>(domain), config);
  auto topic = dds::make_topic(participant, roleswap_dds_ProtocolSample_desc, kProtocolTopic);
  nlohmann::json report;

  // 1. Writers where receivers expect the claimed robot: refused by access control at creation.
  std::vector<std::string> refused, created;
  std::vector<dds::Entity> keep;  // a writer that was wrongly allowed stays alive (and shows in the report)
  std::vector<std::string> foreign = {sender_partition(t, victim)};
  for (RobotId r = 0; r < n; ++r)
    if (r != victim) foreign.push_back(direct_partition(t, victim, r));
  for (const auto& part : foreign) {
    const dds_entity_t pub = dds_create_publisher(participant.get(), dds::Qos().partition(part).get(), nullptr);
    if (pub < 0) {
      refused.push_back(part + " (publisher: " + dds_strretcode(pub) + ")");
      continue;
    }
    keep.emplace_back(pub);
    const dds::Qos wq = qos::protocol_writer();
    const dds_entity_t w = dds_create_writer(pub, topic.get(), wq.get(), nullptr);
    if (w < 0)
      refused.push_back(part + " (writer: " + dds_strretcode(w) + ")");
    else
      created.push_back(part);
  }
  report["foreign_partitions"] = foreign.size();
  report["refused"] = refused;
  report["created"] = created;
  std::fprintf(stderr, "[impersonator] %zu of %zu writers in robot %d's partitions refused\n", refused.size(),
               foreign.size(), claim);

  // 2. Its own partitions (granted): a broadcast writer and one direct writer per receiver.
  auto pub = dds::make_publisher(participant, dds::Qos().partition(sender_partition(t, self)));
  auto writer = dds::make_writer(pub, topic, qos::protocol_writer());
  std::vector<RobotId> receivers;
  for (RobotId r = 0; r < n; ++r)
    if (r != self && r != victim) receivers.push_back(r);
  std::vector<dds::Entity> direct_pubs, direct_writers;
  for (RobotId r : receivers) {
    direct_pubs.push_back(dds::make_publisher(participant, dds::Qos().partition(direct_partition(t, self, r))));
    direct_writers.push_back(dds::make_writer(direct_pubs.back(), topic, qos::protocol_writer()));
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  auto all_matched = [&] {
    if (dds::publication_matched(writer) < static_cast<std::uint32_t>(n - 1)) return false;
    for (const auto& w : direct_writers)
      if (dds::publication_matched(w) < 1) return false;
    return true;
  };
  while (!all_matched() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  report["matched"] = all_matched();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // best-effort samples right at matching may be lost

  std::vector<int> sent(n, 0);
  std::uint16_t mask = 0;
  for (RobotId r : receivers) mask = static_cast<std::uint16_t>(mask | robot_bit(r));
  for (int k = 0; k < count; ++k) {
    // A LOCK the claimed robot could have sent: well formed, far-ahead attempt.
    Message m{};
    m.type = MsgType::lock;
    m.team = t;
    m.from = victim;
    m.attempt = Attempt{2'000'000u + static_cast<std::uint32_t>(k), 0, victim};
    const ProtocolSample b = to_sample(m, mask, n);
    if (dds_write(writer.get(), &b) >= 0)
      for (RobotId r : receivers) ++sent[r];
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    for (std::size_t i = 0; i < receivers.size(); ++i) {
      const ProtocolSample d = to_sample(m, robot_bit(receivers[i]), n);
      if (dds_write(direct_writers[i].get(), &d) >= 0) ++sent[receivers[i]];
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  report["sent"] = sent;
  if (!write_text(json_path, report.dump(2))) return 1;
  return 0;
}
