// roleswap-bench-transport: swap latency over real DDS beside the DDS round-trip time measured in
// the same run, plus the idle cost of a robot process. Everything on loopback.
//
//   roleswap-bench-transport [--domain D] [--swaps N] [--variant V] [--pings N] [--idle-seconds S]
//
// 1. ping-pong with a child process on the protocol topic's QoS: round-trip time (before);
// 2. 4 roleswap-robot processes, robot 1 initiating back to back until N swaps ended: its report
//    gives the swap latency (initiate -> every robot acknowledged holding its new role);
// 3. ping-pong again (after); 4. 4 idle robots for S seconds: CPU and peak RSS per process.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/driver.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/process.hpp"
#include "roleswap/transport/qos.hpp"
#include "roleswap_msgs.h"

using namespace roleswap;
using namespace roleswap::transport;
using namespace std::chrono_literals;

namespace {

const std::string kPartition = "roleswap.bench";

// Both ends react in the reader's listener (on Cyclone's receive thread), as the robots do: the
// round trip is the one a protocol phase would take with a single peer.
struct PingPongEnds {
  int peers;                             // replies that complete one round trip
  std::atomic<int> replies{0};
  std::atomic<std::uint64_t> expected{0};
  std::atomic<int> remaining{0};
  std::atomic<TimeUs> sent_us{0};
  std::vector<TimeUs> rtts;  // written by the listener only while `remaining` > 0
  bool pong_side;
  dds::Participant participant;
  dds::Entity pub, sub, ping_topic, pong_topic, writer, reader;
  dds::GuardCondition done;
  dds::WaitSet ws;

  // `group` names the partition: "one" (a single pong) or "fan" (every pong answers each ping).
  PingPongEnds(std::uint32_t domain, bool pong, const std::string& group, int npeers)
      : peers(npeers), pong_side(pong), participant(domain, loopback_config()), done(participant), ws(participant) {
    pub = dds::make_publisher(participant, dds::Qos().partition(kPartition + "." + group));
    sub = dds::make_subscriber(participant, dds::Qos().partition(kPartition + "." + group));
    ping_topic = dds::make_topic(participant, roleswap_dds_Ping_desc, kPingTopic);
    pong_topic = dds::make_topic(participant, roleswap_dds_Ping_desc, kPongTopic);
    writer = dds::make_writer(pub, pong ? pong_topic : ping_topic, qos::ping_writer());
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &PingPongEnds::on_data);
    const dds::Qos q = qos::ping_reader();
    reader = dds::Entity(dds::check(dds_create_reader(sub.get(), (pong ? ping_topic : pong_topic).get(), q.get(), l),
                                    "dds_create_reader"));
    dds_delete_listener(l);
    ws.attach(done.get(), 1);
  }
  ~PingPongEnds() { dds_set_listener(reader.get(), nullptr); }

  static void on_data(dds_entity_t rd, void* arg) {
    auto* e = static_cast<PingPongEnds*>(arg);
    dds::Taken<roleswap_dds_Ping> batch(rd);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!batch.valid(i)) continue;
      if (e->pong_side) {
        if (batch[i].seq == UINT64_MAX) e->done.trigger();  // told to stop
        dds_write(e->writer.get(), &batch[i]);
        continue;
      }
      if (batch[i].seq != e->expected.load() || e->remaining.load() <= 0) continue;  // late duplicate
      if (e->replies.fetch_add(1) + 1 < e->peers) continue;                         // wait for every pong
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
    dds_write(writer.get(), &p);
  }
};

int run_pong(std::uint32_t domain, bool also_single) {
  PingPongEnds fan(domain, true, "fan", 1);
  std::optional<PingPongEnds> one;
  if (also_single) one.emplace(domain, true, "one", 1);
  fan.ws.wait(DDS_SECS(600));
  return 0;
}

// `count` round trips one after the other (after a warm-up); a lost ping is resent after 50 ms.
Percentiles ping(PingPongEnds& e, int count) {
  for (int phase = 0; phase < 2; ++phase) {
    const int n = phase == 0 ? 100 : count;
    dds_set_guardcondition(e.done.get(), false);
    e.rtts.clear();
    e.remaining.store(n);
    e.send(e.expected.load() + 1);
    while (e.remaining.load() > 0) {
      const std::uint64_t before = e.expected.load();
      if (e.ws.wait(DDS_MSECS(50)) == 0 && e.expected.load() == before && e.remaining.load() > 0)
        e.send(before);  // lost: resend (rare; the sample counts from the resend)
    }
  }
  return percentiles(e.rtts);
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roleswap-bench-transport: swap latency vs DDS round-trip time on loopback"};
  int domain = 120, swaps = 1000, pings = 2000;
  double idle_seconds = 5;
  std::string variant = "hardened", json_path, workdir = "/tmp/roleswap-bench-transport";
  bool pong = false, pong_single = false, persist = false;
  app.add_option("--domain", domain, "DDS domain id (0..229)")->check(CLI::Range(0, 229));
  app.add_option("--swaps", swaps, "swaps to measure")->check(CLI::Range(1, 1000000));
  app.add_option("--pings", pings, "round trips to measure (each time)")->check(CLI::Range(10, 1000000));
  app.add_option("--variant", variant, "protocol variant of the robots");
  app.add_option("--idle-seconds", idle_seconds, "idle measurement length (0: skip)")->check(CLI::Range(0.0, 3600.0));
  app.add_option("--workdir", workdir, "where the robots' reports and logs go");
  app.add_option("--json", json_path, "write the results as JSON to FILE ('-': stdout)");
  app.add_flag("--persist", persist, "robots persist their durable state (--state-dir, no fsync)");
  app.add_flag("--pong", pong, "internal: be a pong side");
  app.add_flag("--pong-single", pong_single, "internal: also answer the single-peer pings");
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  if (!parse_variant(variant)) return usage_error("roleswap-bench-transport", "unknown --variant");
  // Second safety net for anything that reads the environment: the loopback configuration.
  setenv("CYCLONEDDS_URI", "file://" ROLESWAP_LOOPBACK_XML, 0);
  const auto udomain = static_cast<std::uint32_t>(domain);
  if (pong) return run_pong(udomain, pong_single);

  std::filesystem::create_directories(workdir);
  const std::string self_exe = std::filesystem::canonical("/proc/self/exe").string();
  const std::string robot = ROLESWAP_ROBOT_PATH;
  const std::string d = std::to_string(domain);
  nlohmann::json result;

  // 1. round-trip times, before: to one peer process, and to three at once (every one answering:
  //    what one protocol phase of a team of four needs at the least).
  std::vector<ChildProcess> pongers;
  for (int i = 0; i < 3; ++i) {
    std::vector<std::string> args = {self_exe, "--pong", "--domain", d};
    if (i == 0) args.push_back("--pong-single");
    pongers.emplace_back(args);
  }
  PingPongEnds ends(udomain, false, "one", 1);
  PingPongEnds fan(udomain, false, "fan", 3);
  while (dds::publication_matched(ends.writer) < 1 || dds::subscription_matched(ends.reader) < 1 ||
         dds::publication_matched(fan.writer) < 3 || dds::subscription_matched(fan.reader) < 3)
    std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(200ms);
  const Percentiles before = ping(ends, pings);
  const Percentiles fan_before = ping(fan, pings);

  // 2. swaps: robot 1 initiates back to back, the others answer.
  std::vector<ChildProcess> robots;
  std::vector<std::string> reports;
  std::filesystem::remove_all(workdir + "/state");
  for (int id = 0; id < 4; ++id) {
    const std::string report = workdir + "/swap-robot" + std::to_string(id) + ".json";
    std::filesystem::remove(report);
    reports.push_back(report);
    std::vector<std::string> args = {robot, "--domain", d, "--id", std::to_string(id), "--robots", "4",
                                     "--variant", variant, "--quiet", "--json", report, "--seconds", "300"};
    if (id == 1) {
      args.insert(args.end(), {"--back-to-back", "--max-swaps", std::to_string(swaps)});
    }
    if (persist) {
      args.insert(args.end(), {"--state-dir", workdir + "/state"});
    }
    robots.emplace_back(args, workdir + "/swap-robot" + std::to_string(id) + ".log");
  }
  if (robots[1].wait(300s) != 0) {
    std::cerr << "roleswap-bench-transport: the initiating robot failed (see " << workdir << ")\n";
    return 1;
  }
  for (int id : {0, 2, 3}) robots[id].signal(SIGTERM);
  for (int id : {0, 2, 3}) robots[id].wait(10s);
  const nlohmann::json initiator = read_json(reports[1]);
  if (initiator.is_null()) {
    std::cerr << "roleswap-bench-transport: no report from the initiator\n";
    return 1;
  }

  // 3. round-trip times, after.
  const Percentiles after = ping(ends, pings);
  const Percentiles fan_after = ping(fan, pings);
  roleswap_dds_Ping stop{};
  stop.seq = UINT64_MAX;
  for (int i = 0; i < 5; ++i) dds_write(fan.writer.get(), &stop);
  for (auto& p : pongers) p.wait(2s);

  // 4. idle robots.
  nlohmann::json idle = nlohmann::json::array();
  if (idle_seconds > 0) {
    std::vector<ChildProcess> idlers;
    for (int id = 0; id < 4; ++id) {
      const std::string report = workdir + "/idle-robot" + std::to_string(id) + ".json";
      std::filesystem::remove(report);
      idlers.emplace_back(std::vector<std::string>{robot, "--domain", d, "--id", std::to_string(id), "--robots", "4",
                                                   "--quiet", "--json", report, "--seconds",
                                                   std::to_string(idle_seconds)},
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

  const double rtt = 0.5 * static_cast<double>(before.median + after.median);
  const double fan_rtt = 0.5 * static_cast<double>(fan_before.median + fan_after.median);
  const auto lat = initiator["swap_latency_us"];
  const int phases = initiator["phases"].get<int>();
  const double median = lat["median"].get<double>();
  const double ratio = median / rtt;
  std::printf("DDS round trip (ping-pong, protocol QoS, loopback): median %lld us before, %lld us after (p99 %lld / %lld us)\n",
              static_cast<long long>(before.median), static_cast<long long>(after.median),
              static_cast<long long>(before.p99), static_cast<long long>(after.p99));
  std::printf("swap latency (%s%s, 4 robot processes, %llu swaps): median %.0f us, p99 %.0f us\n", variant.c_str(),
              persist ? ", persisting" : "",
              static_cast<unsigned long long>(lat["count"].get<std::uint64_t>()), median, lat["p99"].get<double>());
  std::printf("  = %.2f round trips for %d phases (target <= %.1f)   committed %llu, aborted %llu\n", ratio, phases,
              1.5 * phases, static_cast<unsigned long long>(initiator["swaps"]["committed"].get<std::uint64_t>()),
              static_cast<unsigned long long>(initiator["swaps"]["aborted"].get<std::uint64_t>()));
  std::printf("DDS round trip to 3 peers at once (every one answers): median %lld us before, %lld us after\n",
              static_cast<long long>(fan_before.median), static_cast<long long>(fan_after.median));
  std::printf("  = %.2f fan-out round trips per swap for %d phases\n", median / fan_rtt, phases);
  for (const auto& r : idle)
    std::printf("idle robot %d: %.3f%% CPU over the run, %.3f%% after start-up, max RSS %lld kB\n",
                r["robot"].get<int>(), r["cpu_percent"].get<double>(), r["cpu_percent_after_startup"].get<double>(),
                r["max_rss_kb"].get<long long>());
  result = {{"rtt_us", {{"before", {{"median", before.median}, {"p99", before.p99}}},
                        {"after", {{"median", after.median}, {"p99", after.p99}}}, {"median", rtt}}},
            {"fanout_rtt_us", {{"before", {{"median", fan_before.median}, {"p99", fan_before.p99}}},
                               {"after", {{"median", fan_after.median}, {"p99", fan_after.p99}}},
                               {"median", fan_rtt}}},
            {"fanout_round_trips_per_swap", median / fan_rtt},
            {"swap_latency_us", lat},
            {"variant", variant},
            {"phases", phases},
            {"round_trips_per_swap", ratio},
            {"target_round_trips", 1.5 * phases},
            {"swaps", initiator["swaps"]},
            {"idle", idle}};
  if (!json_path.empty()) write_text(json_path, result.dump(2));
  return 0;
}
