// roleswap-bench-transport: swap latency over real DDS beside the DDS round-trip time measured in
// the same run, plain and (with --secure) under DDS Security side by side, plus the idle cost of a
// robot process. Everything on loopback.
//
//   roleswap-bench-transport [--domain D] [--swaps N] [--variant V] [--pings N] [--idle-seconds S]
//                            [--secure] [--persist] [--json FILE]
//
// Per mode (plain on domain D; with --secure also DDS Security on D+1, credentials made by
// `roleswap-robot keys` in the work directory):
// 1. ping-pong on the protocol topic's QoS and partitions, the pinger as robot 0, three pong
//    processes as robots 1..3: the round trip to one peer (direct partitions 0->1, 1->0) and to
//    three peers at once (robot 0's broadcast partition, every pong answers; what one protocol
//    phase of a team of four needs at the least), before and after the swaps;
// 2. 4 roleswap-robot processes, robot 1 initiating back to back until N swaps ended: its report
//    gives the swap latency (initiate -> every robot acknowledged holding its new role).
// The modes alternate (RTT plain, RTT secure, swaps plain, swaps secure, RTT plain, RTT secure) so
// that a change of machine load hits both. Then 4 idle plain robots for S seconds: CPU and RSS.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/driver.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/process.hpp"
#include "roleswap/transport/qos.hpp"
#include "roleswap/transport/security.hpp"
#include "roleswap_msgs.h"

using namespace roleswap;
using namespace roleswap::transport;
using namespace std::chrono_literals;

namespace {

constexpr std::uint16_t kTeam = 1;

std::string participant_config(const std::string& keys, int robot) {
  return keys.empty() ? loopback_config()
                      : compose_config("", {security_config(keys, robot_identity(static_cast<RobotId>(robot)))});
}

// The pong side, robot `self`: answers every ping (from robot 0's broadcast partition or its direct
// partition to `self`) in the reader's listener, on Cyclone's receive thread, as a robot does.
struct PongEnd {
  dds::Participant participant;
  dds::Entity topic_ping, topic_pong, sub, pub, reader, writer;
  dds::GuardCondition done;
  dds::WaitSet ws;
  PongEnd(std::uint32_t domain, const std::string& keys, RobotId self)
      : participant(domain, participant_config(keys, self)), done(participant), ws(participant) {
    topic_ping = dds::make_topic(participant, roleswap_dds_Ping_desc, kPingTopic);
    topic_pong = dds::make_topic(participant, roleswap_dds_Ping_desc, kPongTopic);
    sub = dds::make_subscriber(participant,
                               dds::Qos().partitions(sender_partition(kTeam, 0), direct_partition(kTeam, 0, self)));
    pub = dds::make_publisher(participant, dds::Qos().partition(direct_partition(kTeam, self, 0)));
    writer = dds::make_writer(pub, topic_pong, qos::ping_writer());
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &PongEnd::on_data);
    const dds::Qos q = qos::ping_reader();
    reader = dds::Entity(dds::check(dds_create_reader(sub.get(), topic_ping.get(), q.get(), l), "dds_create_reader"));
    dds_delete_listener(l);
    ws.attach(done.get(), 1);
  }
  ~PongEnd() { dds_set_listener(reader.get(), nullptr); }
  static void on_data(dds_entity_t rd, void* arg) {
    auto* e = static_cast<PongEnd*>(arg);
    dds::Taken<roleswap_dds_Ping> batch(rd);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!batch.valid(i)) continue;
      if (batch[i].seq == UINT64_MAX) e->done.trigger();  // told to stop
      dds_write(e->writer.get(), &batch[i]);
    }
  }
};

// The ping side, robot 0: one writer to robot 1 alone, one broadcast writer, one reader of every
// pong. A round trip ends when `peers` replies to the current ping arrived.
struct PingEnd {
  dds::Participant participant;
  dds::Entity topic_ping, topic_pong, pub_one, pub_fan, sub, writer_one, writer_fan, reader;
  dds::GuardCondition done;
  dds::WaitSet ws;
  std::atomic<int> peers{1};
  std::atomic<dds_entity_t> writer{0};
  std::atomic<int> replies{0};
  std::atomic<std::uint64_t> expected{0};
  std::atomic<int> remaining{0};
  std::atomic<TimeUs> sent_us{0};
  std::vector<TimeUs> rtts;  // written by the listener only while `remaining` > 0

  PingEnd(std::uint32_t domain, const std::string& keys)
      : participant(domain, participant_config(keys, 0)), done(participant), ws(participant) {
    topic_ping = dds::make_topic(participant, roleswap_dds_Ping_desc, kPingTopic);
    topic_pong = dds::make_topic(participant, roleswap_dds_Ping_desc, kPongTopic);
    pub_one = dds::make_publisher(participant, dds::Qos().partition(direct_partition(kTeam, 0, 1)));
    pub_fan = dds::make_publisher(participant, dds::Qos().partition(sender_partition(kTeam, 0)));
    writer_one = dds::make_writer(pub_one, topic_ping, qos::ping_writer());
    writer_fan = dds::make_writer(pub_fan, topic_ping, qos::ping_writer());
    const std::string p1 = direct_partition(kTeam, 1, 0), p2 = direct_partition(kTeam, 2, 0),
                      p3 = direct_partition(kTeam, 3, 0);
    const char* names[3] = {p1.c_str(), p2.c_str(), p3.c_str()};
    dds::Qos sq;
    dds_qset_partition(sq.get(), 3, names);
    sub = dds::make_subscriber(participant, sq);
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &PingEnd::on_data);
    const dds::Qos q = qos::ping_reader();
    reader = dds::Entity(dds::check(dds_create_reader(sub.get(), topic_pong.get(), q.get(), l), "dds_create_reader"));
    dds_delete_listener(l);
    ws.attach(done.get(), 1);
  }
  ~PingEnd() { dds_set_listener(reader.get(), nullptr); }
  bool matched() const {
    return dds::publication_matched(writer_one) >= 1 && dds::publication_matched(writer_fan) >= 3 &&
           dds::subscription_matched(reader) >= 3;
  }

  static void on_data(dds_entity_t rd, void* arg) {
    auto* e = static_cast<PingEnd*>(arg);
    dds::Taken<roleswap_dds_Ping> batch(rd);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!batch.valid(i)) continue;
      if (batch[i].seq != e->expected.load() || e->remaining.load() <= 0) continue;  // late duplicate
      if (e->replies.fetch_add(1) + 1 < e->peers.load()) continue;                 // wait for every pong
      e->rtts.push_back(monotonic_us() - e->sent_us.load());
      if (e->remaining.fetch_sub(1) == 1) {
        e->done.trigger();
        continue;
      }
      e->send(e->expected.load() + 1);
    }
  }
  void send(std::uint64_t seq) {
    roleswap_dds_Ping p{};
    p.seq = seq;
    replies.store(0);
    expected.store(seq);
    sent_us.store(monotonic_us());
    dds_write(writer.load(), &p);
  }
  // `count` round trips one after the other (after a warm-up), to one peer or to all three; a lost
  // ping is resent after 50 ms.
  Percentiles measure(bool fan, int count) {
    peers.store(fan ? 3 : 1);
    writer.store(fan ? writer_fan.get() : writer_one.get());
    for (int phase = 0; phase < 2; ++phase) {
      const int n = phase == 0 ? 100 : count;
      dds_set_guardcondition(done.get(), false);
      rtts.clear();
      remaining.store(n);
      send(expected.load() + 1);
      while (remaining.load() > 0) {
        const std::uint64_t before = expected.load();
        if (ws.wait(DDS_MSECS(50)) == 0 && expected.load() == before && remaining.load() > 0)
          send(before);  // lost: resend (rare; the sample counts from the resend)
      }
    }
    return percentiles(rtts);
  }
  void stop_pongs() {
    roleswap_dds_Ping stop{};
    stop.seq = UINT64_MAX;
    for (int i = 0; i < 5; ++i) dds_write(writer_fan.get(), &stop);
  }
};

int run_pong(std::uint32_t domain, const std::string& keys, int self) {
  PongEnd pong(domain, keys, static_cast<RobotId>(self));
  pong.ws.wait(DDS_SECS(1800));
  return 0;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (...) {
    return nullptr;
  }
}

nlohmann::json pct(const Percentiles& p) { return {{"median", p.median}, {"p99", p.p99}, {"count", p.count}}; }

struct Mode {
  std::string name;     // plain | secure
  std::uint32_t domain = 0;
  std::string keys;     // empty: plain
  std::vector<ChildProcess> pongs;
  std::optional<PingEnd> ping;
  Percentiles one_before, fan_before, one_after, fan_after;
  nlohmann::json initiator;
  double startup_ms = 0;  // slowest robot, until every teammate matched
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roleswap-bench-transport: swap latency vs DDS round-trip time on loopback (plain and secure)"};
  int domain = 130, swaps = 1000, pings = 2000, pong_as = 0;
  double idle_seconds = 5;
  std::string variant = "hardened", json_path, workdir = "/tmp/roleswap-bench-transport", pong_keys;
  bool pong = false, persist = false, secure = false;
  app.add_option("--domain", domain, "DDS domain id (0..228; --secure also uses the next one)")->check(CLI::Range(0, 228));
  app.add_option("--swaps", swaps, "swaps to measure per mode")->check(CLI::Range(1, 1000000));
  app.add_option("--pings", pings, "round trips to measure (each time)")->check(CLI::Range(10, 1000000));
  app.add_option("--variant", variant, "protocol variant of the robots");
  app.add_option("--idle-seconds", idle_seconds, "idle measurement length (0: skip)")->check(CLI::Range(0.0, 3600.0));
  app.add_option("--workdir", workdir, "where the robots' reports, logs and the secure mode's keys go");
  app.add_option("--json", json_path, "write the results as JSON to FILE ('-': stdout)");
  app.add_flag("--persist", persist, "robots persist their durable state (--state-dir, no fsync)");
  app.add_flag("--secure", secure, "also measure everything under DDS Security, side by side");
  app.add_flag("--pong", pong, "internal: be a pong side");
  app.add_option("--pong-as", pong_as, "internal: the pong side's robot id")->check(CLI::Range(1, 3));
  app.add_option("--pong-keys", pong_keys, "internal: the pong side's team directory (secure)");
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  if (!parse_variant(variant)) return usage_error("roleswap-bench-transport", "unknown --variant");
  // Second safety net for anything that reads the environment: the loopback configuration.
  setenv("CYCLONEDDS_URI", "file://" ROLESWAP_LOOPBACK_XML, 0);
  if (pong) return run_pong(static_cast<std::uint32_t>(domain), pong_keys, pong_as);

  std::filesystem::create_directories(workdir);
  const std::string self_exe = std::filesystem::canonical("/proc/self/exe").string();
  const std::string robot = ROLESWAP_ROBOT_PATH;
  std::vector<Mode> modes(secure ? 2 : 1);
  modes[0].name = "plain";
  modes[0].domain = static_cast<std::uint32_t>(domain);
  if (secure) {
    modes[1].name = "secure";
    modes[1].domain = static_cast<std::uint32_t>(domain + 1);
    modes[1].keys = workdir + "/keys";
    ChildProcess keys({robot, "keys", "--team", "1", "--robots", "4", "--out", modes[1].keys, "--force"},
                      workdir + "/keys.log");
    if (keys.wait(60s) != 0) {
      std::cerr << "roleswap-bench-transport: roleswap-robot keys failed (see " << workdir << "/keys.log)\n";
      return 1;
    }
  }

  // Ping-pong ends for every mode.
  for (auto& m : modes) {
    for (int k = 1; k <= 3; ++k) {
      std::vector<std::string> args = {self_exe, "--pong", "--pong-as", std::to_string(k), "--domain",
                                       std::to_string(m.domain)};
      if (!m.keys.empty()) args.insert(args.end(), {"--pong-keys", m.keys});
      m.pongs.emplace_back(args, workdir + "/pong-" + m.name + std::to_string(k) + ".log");
    }
    m.ping.emplace(m.domain, m.keys);
  }
  for (auto& m : modes) {
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (!m.ping->matched() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
    if (!m.ping->matched()) {
      std::cerr << "roleswap-bench-transport: the " << m.name << " pong processes never matched\n";
      return 1;
    }
  }
  std::this_thread::sleep_for(200ms);
  for (auto& m : modes) {
    m.one_before = m.ping->measure(false, pings);
    m.fan_before = m.ping->measure(true, pings);
  }

  // Swaps, one mode after the other: robot 1 initiates back to back, the others answer.
  for (auto& m : modes) {
    std::vector<ChildProcess> robots;
    std::vector<std::string> reports;
    const std::string state = workdir + "/state-" + m.name;
    std::filesystem::remove_all(state);
    for (int id = 0; id < 4; ++id) {
      const std::string report = workdir + "/swap-" + m.name + "-robot" + std::to_string(id) + ".json";
      std::filesystem::remove(report);
      reports.push_back(report);
      std::vector<std::string> args = {robot, "--domain", std::to_string(m.domain), "--id", std::to_string(id),
                                       "--robots", "4", "--variant", variant, "--quiet", "--json", report,
                                       "--seconds", "600", "--wait-peers-ms", "30000"};
      if (id == 1) args.insert(args.end(), {"--back-to-back", "--max-swaps", std::to_string(swaps)});
      if (persist) args.insert(args.end(), {"--state-dir", state});
      if (!m.keys.empty()) args.insert(args.end(), {"--secure", m.keys});
      robots.emplace_back(args, workdir + "/swap-" + m.name + "-robot" + std::to_string(id) + ".log");
    }
    if (robots[1].wait(600s) != 0) {
      std::cerr << "roleswap-bench-transport: the initiating robot failed (see " << workdir << ")\n";
      return 1;
    }
    for (int id : {0, 2, 3}) robots[id].signal(SIGTERM);
    for (int id : {0, 2, 3}) robots[id].wait(10s);
    m.initiator = read_json(reports[1]);
    if (m.initiator.is_null()) {
      std::cerr << "roleswap-bench-transport: no report from the initiator\n";
      return 1;
    }
    for (const auto& r : reports) {
      const auto j = read_json(r);
      if (!j.is_null() && !j["startup_ms"].is_null()) m.startup_ms = std::max(m.startup_ms, j["startup_ms"].get<double>());
    }
  }

  for (auto& m : modes) {
    m.one_after = m.ping->measure(false, pings);
    m.fan_after = m.ping->measure(true, pings);
    m.ping->stop_pongs();
  }
  for (auto& m : modes)
    for (auto& p : m.pongs) p.wait(3s);

  // Idle robots (plain).
  nlohmann::json idle = nlohmann::json::array();
  if (idle_seconds > 0) {
    std::vector<ChildProcess> idlers;
    for (int id = 0; id < 4; ++id) {
      const std::string report = workdir + "/idle-robot" + std::to_string(id) + ".json";
      std::filesystem::remove(report);
      idlers.emplace_back(std::vector<std::string>{robot, "--domain", std::to_string(domain), "--id",
                                                   std::to_string(id), "--robots", "4", "--quiet", "--json", report,
                                                   "--seconds", std::to_string(idle_seconds)},
                          workdir + "/idle-robot" + std::to_string(id) + ".log");
    }
    for (int id = 0; id < 4; ++id) {
      idlers[id].wait(std::chrono::milliseconds(static_cast<long>(idle_seconds * 1000) + 20000));
      const auto r = read_json(workdir + "/idle-robot" + std::to_string(id) + ".json");
      if (!r.is_null())
        idle.push_back({{"robot", id}, {"cpu_seconds", r["cpu_seconds"]}, {"max_rss_kb", r["max_rss_kb"]},
                        {"cpu_percent", 100.0 * r["cpu_seconds"].get<double>() / idle_seconds},
                        {"cpu_percent_after_startup", r["cpu_after_startup"]["percent"]}});
    }
  }

  nlohmann::json result;
  for (auto& m : modes) {
    const double rtt = 0.5 * static_cast<double>(m.one_before.median + m.one_after.median);
    const double fan_rtt = 0.5 * static_cast<double>(m.fan_before.median + m.fan_after.median);
    const auto lat = m.initiator["swap_latency_us"];
    const int phases = m.initiator["phases"].get<int>();
    const double median = lat["median"].get<double>();
    std::printf("[%s] DDS round trip to 1 peer (ping-pong, protocol QoS, loopback): median %lld us before, %lld us after "
                "(p99 %lld / %lld us)\n",
                m.name.c_str(), static_cast<long long>(m.one_before.median), static_cast<long long>(m.one_after.median),
                static_cast<long long>(m.one_before.p99), static_cast<long long>(m.one_after.p99));
    std::printf("[%s] DDS round trip to 3 peers at once (every one answers): median %lld us before, %lld us after\n",
                m.name.c_str(), static_cast<long long>(m.fan_before.median), static_cast<long long>(m.fan_after.median));
    std::printf("[%s] swap latency (%s%s, 4 robot processes, %llu swaps): median %.0f us, p99 %.0f us; start-up %.0f ms\n",
                m.name.c_str(), variant.c_str(), persist ? ", persisting" : "",
                static_cast<unsigned long long>(lat["count"].get<std::uint64_t>()), median, lat["p99"].get<double>(),
                m.startup_ms);
    std::printf("[%s]   = %.2f single-peer round trips for %d round trips of the protocol (target <= %.1f); "
                "%.2f fan-out round trips (target <= %.1f)   committed %llu, aborted %llu\n",
                m.name.c_str(), median / rtt, phases, 1.5 * phases, median / fan_rtt, 1.5 * phases,
                static_cast<unsigned long long>(m.initiator["swaps"]["committed"].get<std::uint64_t>()),
                static_cast<unsigned long long>(m.initiator["swaps"]["aborted"].get<std::uint64_t>()));
    result[m.name] = {{"rtt_us", {{"before", pct(m.one_before)}, {"after", pct(m.one_after)}, {"median", rtt}}},
                      {"fanout_rtt_us", {{"before", pct(m.fan_before)}, {"after", pct(m.fan_after)}, {"median", fan_rtt}}},
                      {"swap_latency_us", lat},
                      {"round_trips_per_swap", median / rtt},
                      {"fanout_round_trips_per_swap", median / fan_rtt},
                      {"target_round_trips", 1.5 * phases},
                      {"phases", phases},
                      {"startup_ms_slowest", m.startup_ms},
                      {"swaps", m.initiator["swaps"]}};
  }
  if (secure) {
    const double ratio = result["secure"]["swap_latency_us"]["median"].get<double>() /
                         std::max(1.0, result["plain"]["swap_latency_us"]["median"].get<double>());
    const double rtt_ratio = result["secure"]["rtt_us"]["median"].get<double>() /
                             std::max(1.0, result["plain"]["rtt_us"]["median"].get<double>());
    std::printf("secure / plain: swap latency median %.2fx (target <= 2), single-peer round trip %.2fx\n", ratio, rtt_ratio);
    result["secure_vs_plain"] = {{"swap_latency_median", ratio}, {"rtt_median", rtt_ratio}};
  }
  for (const auto& r : idle)
    std::printf("idle robot %d: %.3f%% CPU over the run, %.3f%% after start-up, max RSS %lld kB\n",
                r["robot"].get<int>(), r["cpu_percent"].get<double>(), r["cpu_percent_after_startup"].get<double>(),
                r["max_rss_kb"].get<long long>());
  result["variant"] = variant;
  result["idle"] = idle;
  if (!json_path.empty()) write_text(json_path, result.dump(2));
  return 0;
}
