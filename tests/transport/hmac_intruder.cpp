// roleswap-test-intruder: a participant on the team's domain (loopback, no DDS Security) that knows
// everything but the team key. It listens to the team's protocol samples for --listen seconds, then
// publishes, paced, on the team partition: forged samples (tagged with a wrong key), bit-flipped and
// tag-flipped copies of genuine samples, truncated ones (tags cut or removed) and verbatim replays.
// It writes how many of each it addressed to each robot (--json), so that the test can compare
// them with the robots' rejection counters.
#include <CLI/CLI.hpp>

#include <bit>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "roleswap/rng.hpp"
#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/codec.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/qos.hpp"
#include "roleswap/transport/security.hpp"

using namespace roleswap;
using namespace roleswap::transport;

namespace {
struct Captured {
  ProtocolSample s{};
  std::vector<std::uint8_t> auth;
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roleswap-test-intruder: forges, alters, truncates and replays protocol samples"};
  int domain = 0, team = 1, robots = 4, per_kind = 20;
  double listen_s = 2;
  std::uint64_t seed = 1;
  std::string json_path = "-";
  app.add_option("--domain", domain)->check(CLI::Range(0, 229));
  app.add_option("--team", team)->check(CLI::Range(1, 65535));
  app.add_option("--robots", robots)->check(CLI::Range(2, 16));
  app.add_option("--listen", listen_s, "seconds of genuine traffic to capture first")->check(CLI::Range(0.1, 60.0));
  app.add_option("--per-kind", per_kind, "samples of each kind to publish")->check(CLI::Range(1, 1000));
  app.add_option("--seed", seed);
  app.add_option("--json", json_path);
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  std::fprintf(stderr, "[intruder] seed %llu\n", static_cast<unsigned long long>(seed));
  SplitMix64 rng(seed);
  const auto team_id = static_cast<std::uint16_t>(team);
  const auto n = static_cast<std::uint8_t>(robots);

  dds::Participant participant(static_cast<dds_domainid_t>(domain), loopback_config());
  auto topic = dds::make_topic(participant, roleswap_dds_ProtocolSample_desc, kProtocolTopic);
  // Listen on every robot's sender and direct partitions.
  std::vector<std::string> parts;
  for (RobotId s = 0; s < n; ++s) {
    parts.push_back(sender_partition(team_id, s));
    for (RobotId r = 0; r < n; ++r)
      if (r != s) parts.push_back(direct_partition(team_id, s, r));
  }
  std::vector<const char*> names;
  for (const auto& p : parts) names.push_back(p.c_str());
  dds::Qos sq;
  dds_qset_partition(sq.get(), static_cast<uint32_t>(names.size()), names.data());
  auto subscriber = dds::make_subscriber(participant, sq);
  auto reader = dds::make_reader(subscriber, topic, qos::protocol_reader());
  // Without DDS Security it may publish in any robot's sender partition: one writer per robot, so
  // that each sample travels where its `from` is expected (the HMAC tags are what it must beat).
  std::vector<dds::Entity> publishers, writers;
  for (RobotId s = 0; s < n; ++s) {
    publishers.push_back(dds::make_publisher(participant, dds::Qos().partition(sender_partition(team_id, s))));
    writers.push_back(dds::make_writer(publishers.back(), topic, qos::protocol_writer()));
  }

  std::vector<Captured> captured;
  std::size_t early = 0;  // samples captured in the first half: attempts long finished when replayed
  const auto half = std::chrono::steady_clock::now() + std::chrono::duration<double>(listen_s / 2);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(listen_s);
  while (std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    dds::Taken<ProtocolSample> batch(reader.get());
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!batch.valid(i)) continue;
      Captured c;
      c.s = batch[i];
      c.auth.assign(batch[i].auth._buffer, batch[i].auth._buffer + batch[i].auth._length);
      c.s.auth._buffer = nullptr;
      captured.push_back(std::move(c));
    }
    if (std::chrono::steady_clock::now() < half) early = captured.size();
  }
  std::fprintf(stderr, "[intruder] captured %zu genuine samples\n", captured.size());
  if (captured.empty() || early == 0) return 1;
  auto matched = [&] {
    for (const auto& w : writers)
      if (dds::publication_matched(w) < static_cast<std::uint32_t>(n - 1)) return false;
    return true;
  };
  for (int i = 0; i < 200 && !matched(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));

  nlohmann::json sent;
  auto count = [&](const char* kind, std::uint16_t mask) {
    if (!sent.contains(kind)) sent[kind] = std::vector<int>(n, 0);
    for (RobotId r = 0; r < n; ++r)
      if (mask & robot_bit(r)) sent[kind][r] = sent[kind][r].get<int>() + 1;
  };
  auto publish = [&](ProtocolSample s, std::vector<std::uint8_t> auth, const char* kind) {
    s.auth._buffer = auth.data();
    s.auth._length = static_cast<std::uint32_t>(auth.size());
    s.auth._maximum = s.auth._length;
    s.auth._release = false;
    if (s.from >= n) return;
    if (dds_write(writers[s.from].get(), &s) >= 0) count(kind, s.to_mask);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // paced: best-effort readers keep up
  };
  auto pick = [&]() -> const Captured& { return captured[rng.next() % captured.size()]; };

  TeamKey wrong;
  for (auto& b : wrong.bytes) b = static_cast<std::uint8_t>(rng.next());
  for (int k = 0; k < per_kind; ++k) {
    // Forged: a fresh LOCK from robot 1 to everyone else, with a far-ahead attempt, tagged with a guessed key.
    Message m{};
    m.type = MsgType::lock;
    m.team = team_id;
    m.from = 1;
    m.sender_incarnation = 0;
    m.attempt = Attempt{1'000'000u + static_cast<std::uint32_t>(k), 0, 1};
    const auto mask = static_cast<std::uint16_t>(((1u << n) - 1u) & ~robot_bit(1) & 0x0Fu);
    ProtocolSample f = to_sample(m, mask, n);
    SampleTags t = make_tags(m, mask, n, wrong);
    publish(f, std::vector<std::uint8_t>(t.bytes, t.bytes + t.size), "forged");

    // Bit-flipped: a genuine sample with one bit of its attempt number changed, tags intact.
    const Captured& g = pick();
    ProtocolSample b = g.s;
    b.attempt_seq ^= 1u << (8 + k % 16);
    publish(b, g.auth, "bit_flipped");
    // Tag-flipped: a genuine sample with one bit changed in every receiver's tag (a receiver checks
    // only its own tag: flipping one would leave the others a verbatim replay).
    const Captured& h = pick();
    auto tag = h.auth;
    for (std::size_t at = static_cast<std::size_t>(k) % kTagSize; at < tag.size(); at += kTagSize)
      tag[at] ^= static_cast<std::uint8_t>(1u << (k % 8));
    publish(h.s, tag, "tag_flipped");
    // Truncated: the tags cut short, or no tags at all.
    const Captured& c = pick();
    auto cut = c.auth;
    cut.resize(k % 2 == 0 ? 0 : cut.size() - 8);
    publish(c.s, cut, "truncated");
  }
  // Replays: genuine samples from the first half of the capture, verbatim (their tags verify).
  for (int k = 0; k < per_kind; ++k) {
    const Captured& r = captured[rng.next() % early];
    publish(r.s, r.auth, "replayed");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  sent["captured"] = captured.size();
  sent["seed"] = seed;
  if (!write_text(json_path, sent.dump(2))) return 1;
  return 0;
}
