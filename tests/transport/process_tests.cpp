// Real processes on real DDS (loopback only): roleswap-robot teams, the monitor, a killed and
// restarted robot, a foreign team, an intruder. Every test uses its own domain id so that CTest
// may run them in parallel. Assertions are on behaviour (outcomes, counters), never on timing.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "roleswap/transport/codec.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/process.hpp"
#include "roleswap/transport/qos.hpp"
#include "process_fixture.hpp"
#include "test_domain.hpp"

using namespace roleswap;
using namespace roleswap::transport;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

class ProcessTest : public roleswap::transport::testing::ProcessFixture {
 protected:
  ProcessTest() : ProcessFixture("roleswap-transport") {}

  ChildProcess robot(int domain, int team, int id, std::vector<std::string> extra, const std::string& tag = "") {
    const std::string name = "t" + std::to_string(team) + "r" + std::to_string(id) + tag;
    std::vector<std::string> args = {ROLESWAP_ROBOT_PATH, "--domain", std::to_string(domain), "--team",
                                     std::to_string(team), "--id", std::to_string(id), "--robots", "4",
                                     "--json", path(name + ".json")};
    args.insert(args.end(), extra.begin(), extra.end());
    return spawn(args, name);
  }
  ChildProcess monitor(int domain, int team, double seconds) {
    const std::string name = "monitor" + std::to_string(team);
    return spawn({ROLESWAP_MONITOR_PATH, "--domain", std::to_string(domain), "--team", std::to_string(team),
                  "--robots", "4", "--seconds", std::to_string(seconds), "--json", path(name + ".json")},
                 name);
  }
  // Roles in the robots' final reports: never two robots with one role.
  static std::vector<int> final_roles(const std::vector<json>& reports) {
    std::vector<int> roles;
    for (const auto& r : reports) roles.push_back(r["role"].is_null() ? -1 : r["role"].get<int>());
    return roles;
  }
  static void expect_exclusive(const std::vector<int>& roles) {
    std::set<int> held;
    for (int r : roles) {
      if (r >= 0) {
        EXPECT_TRUE(held.insert(r).second) << "role " << r << " held twice at the end";
      }
    }
  }
};

std::vector<std::string> initiating(int id, const std::vector<std::string>& more = {}) {
  std::vector<std::string> a = {"--initiate-every", std::to_string(150 + 23 * id)};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

}  // namespace

TEST_F(ProcessTest, FourRobotsSwapAndTheMonitorSeesNoConflict) {
  const int domain = test_domain(1);
  auto mon = monitor(domain, 1, 6.5);
  std::vector<ChildProcess> robots;
  for (int id = 0; id < 4; ++id)
    robots.push_back(robot(domain, 1, id, initiating(id, {"--seconds", "5", "--initiate-for", "3"})));
  for (auto& r : robots) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon.wait(30s), 0);

  std::vector<json> reports;
  std::uint64_t committed = 0;
  for (int id = 0; id < 4; ++id) {
    reports.push_back(report("t1r" + std::to_string(id)));
    ASSERT_FALSE(reports.back().is_null());
    committed += reports.back()["swaps"]["committed"].get<std::uint64_t>();
    EXPECT_TRUE(reports.back()["messages"]["rejected"].empty()) << reports.back()["messages"]["rejected"];
    EXPECT_GT(reports.back()["messages"]["received"].get<int>(), 0);
  }
  EXPECT_GE(committed, 4u);
  // Settled team: every role held by exactly one robot, the goalie still with robot 0.
  std::vector<int> roles = final_roles(reports);
  EXPECT_EQ(roles[0], 0);
  std::sort(roles.begin(), roles.end());
  EXPECT_EQ(roles, (std::vector<int>{0, 1, 2, 3}));
  // The initiator measured its committed swaps.
  const json m = report("monitor1");
  ASSERT_FALSE(m.is_null());
  EXPECT_EQ(m["conflicts"].get<int>(), 0) << m["details"];
  EXPECT_EQ(m["robots_seen"].size(), 4u);
  EXPECT_GT(m["announcements"].get<int>(), 8);
  // The monitor's view agrees with the robots' own: the roles they held when they left.
  for (int id = 0; id < 4; ++id) EXPECT_EQ(m["roles_before_leaving"][id], reports[id]["role"]) << id;
}

TEST_F(ProcessTest, ChaosLossDelayAndDuplicationStillNoConflict) {
  const int domain = test_domain(2);
  auto mon = monitor(domain, 1, 15.5);
  std::vector<ChildProcess> robots;
  // One initiator: with 30% loss a lock phase (no resends: 6 messages must all arrive) mostly
  // fails and leaves robots locked until their lock timeout, so several initiators would mostly
  // pre-empt each other. A lock phase then succeeds about one try in six (six messages, each
  // arriving with probability 0.74 counting duplicates), so a swap takes about a second: run 12 s.
  for (int id = 0; id < 4; ++id) {
    // Faster timers and more lock retries than the defaults (which suit a wireless LAN with
    // little loss): a stale lock clears in 200 ms, an aborted lock phase is retried up to 20 times.
    std::vector<std::string> a = {"--seconds", "14", "--loss", "0.3", "--delay-ms", "1..8",
                                  "--duplicate", "0.2", "--reorder", "0.05", "--ack-timeout-ms", "40",
                                  "--lock-timeout-ms", "200", "--lock-retries", "20", "--backoff-ms", "10..60"};
    if (id == 1) a.insert(a.end(), {"--initiate-every", "150", "--initiate-for", "12"});
    robots.push_back(robot(domain, 1, id, a));
  }
  for (auto& r : robots) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon.wait(30s), 0);
  std::vector<json> reports;
  std::uint64_t committed = 0, dropped = 0, duplicated = 0, aborted = 0;
  for (int id = 0; id < 4; ++id) {
    reports.push_back(report("t1r" + std::to_string(id)));
    ASSERT_FALSE(reports.back().is_null());
    const json& r = reports.back();
    committed += r["swaps"]["committed"].get<std::uint64_t>();
    aborted += r["swaps"]["aborted"].get<std::uint64_t>();
    dropped += r["chaos"]["dropped"].get<std::uint64_t>();
    duplicated += r["chaos"]["duplicated"].get<std::uint64_t>();
    EXPECT_TRUE(r["messages"]["rejected"].empty());
  }
  std::printf("chaos: %llu committed, %llu aborted, %llu dropped, %llu duplicated\n",
              static_cast<unsigned long long>(committed), static_cast<unsigned long long>(aborted),
              static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(duplicated));
  EXPECT_GT(dropped, 0u);
  EXPECT_GT(duplicated, 0u);
  EXPECT_GE(committed, 1u) << "aborted " << aborted;
  expect_exclusive(final_roles(reports));
  const json m = report("monitor1");
  ASSERT_FALSE(m.is_null());
  EXPECT_EQ(m["conflicts"].get<int>(), 0) << m["details"];
}

TEST_F(ProcessTest, KilledRobotRestartsFromItsStateAndTheTeamRepairs) {
  const int domain = test_domain(3);
  const std::string state = path("state");
  auto mon = monitor(domain, 1, 8.5);
  std::vector<ChildProcess> robots;
  for (int id = 0; id < 4; ++id) {
    std::vector<std::string> a = {"--seconds", id == 2 ? "60" : "7.5", "--state-dir", state};
    if (id != 2) a = initiating(id, {"--seconds", "7.5", "--initiate-for", "4.5", "--state-dir", state});
    robots.push_back(robot(domain, 1, id, a));
  }
  std::this_thread::sleep_for(1500ms);
  robots[2].signal(SIGKILL);  // a crash: no goodbye, nothing flushed
  EXPECT_EQ(robots[2].wait(5s), -1);
  std::this_thread::sleep_for(1000ms);
  robots[2] = robot(domain, 1, 2, {"--seconds", "4.5", "--state-dir", state}, "-restarted");
  for (auto& r : robots) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon.wait(30s), 0);

  std::vector<json> reports;
  for (int id = 0; id < 4; ++id) {
    reports.push_back(report("t1r" + std::to_string(id) + (id == 2 ? "-restarted" : "")));
    ASSERT_FALSE(reports.back().is_null());
  }
  EXPECT_EQ(reports[2]["incarnation"].get<int>(), 1) << "restarted robots come back with a new incarnation";
  EXPECT_GE(reports[2]["persists"].get<int>(), 1);
  std::vector<int> roles = final_roles(reports);
  std::sort(roles.begin(), roles.end());
  EXPECT_EQ(roles, (std::vector<int>{0, 1, 2, 3})) << "the repair gave the restarted robot the missing role";
  const json m = report("monitor1");
  ASSERT_FALSE(m.is_null());
  EXPECT_EQ(m["conflicts"].get<int>(), 0) << m["details"];
}

TEST_F(ProcessTest, LivelinessReportsACrashedTeammateButNotOneThatLeft) {
  // Robot 3 crashes (SIGKILL: its writers stay matched until the participant lease, 10 s, but stop
  // being alive after the 1 s liveliness lease); robot 2 leaves cleanly. Robots 0 and 1 run on.
  const int domain = test_domain(6);
  std::vector<ChildProcess> robots;
  for (int id = 0; id < 4; ++id)
    robots.push_back(robot(domain, 1, id, {"--seconds", id == 2 ? "2.5" : id == 3 ? "60" : "5.5"}));
  std::this_thread::sleep_for(1500ms);
  robots[3].signal(SIGKILL);
  EXPECT_EQ(robots[3].wait(5s), -1);
  for (int id : {0, 1, 2}) EXPECT_EQ(robots[id].wait(30s), 0);
  for (int id : {0, 1}) {
    const json r = report("t1r" + std::to_string(id));
    ASSERT_FALSE(r.is_null());
    const json& l = r["liveliness"];
    EXPECT_EQ(l["ever_lost"], json::array({3})) << l;  // the crash, and only the crash
    EXPECT_EQ(l["lost_now"], json::array({3})) << l;
    EXPECT_EQ(l["lost_events"].get<int>(), 1) << l;
    EXPECT_FALSE(r["startup_ms"].is_null());
  }
}

TEST_F(ProcessTest, ForeignTeamOnTheSameDomainIsNotHeard) {
  const int domain = test_domain(4);
  auto mon1 = monitor(domain, 1, 5);
  auto mon2 = monitor(domain, 2, 5);
  std::vector<ChildProcess> robots;
  for (int team : {1, 2})
    for (int id = 0; id < 4; ++id)
      robots.push_back(robot(domain, team, id, initiating(id, {"--seconds", "4", "--initiate-for", "3", "-q"})));
  for (auto& r : robots) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon1.wait(30s), 0);
  EXPECT_EQ(mon2.wait(30s), 0);
  for (int team : {1, 2}) {
    std::uint64_t committed = 0;
    for (int id = 0; id < 4; ++id) {
      const json r = report("t" + std::to_string(team) + "r" + std::to_string(id));
      ASSERT_FALSE(r.is_null());
      // Same robot ids, same topics, same domain: only the partition keeps the teams apart, and
      // nothing of the other team ever arrived (not even to be refused).
      EXPECT_TRUE(r["messages"]["rejected"].empty()) << r["messages"]["rejected"];
      EXPECT_EQ(count(r["messages"]["refused"], "wrong-team"), 0u);
      committed += r["swaps"]["committed"].get<std::uint64_t>();
    }
    EXPECT_GE(committed, 1u);
    const json m = report("monitor" + std::to_string(team));
    ASSERT_FALSE(m.is_null());
    EXPECT_EQ(m["conflicts"].get<int>(), 0);
    EXPECT_TRUE(m["rejected"].empty()) << m["rejected"];
    EXPECT_EQ(m["robots_seen"].size(), 4u);
  }
}

TEST_F(ProcessTest, ForgedAndMalformedSamplesAreRejectedAndCounted) {
  const int domain = test_domain(5);
  auto mon = monitor(domain, 1, 5);
  std::vector<ChildProcess> robots;
  for (int id = 0; id < 4; ++id) robots.push_back(robot(domain, 1, id, {"--seconds", "4"}));

  {
    // The intruder: a participant in team 1's partitions, writing what no robot would write.
    dds::Participant p(domain, loopback_config());
    auto topic = dds::make_topic(p, roleswap_dds_ProtocolSample_desc, kProtocolTopic);
    auto roles = dds::make_topic(p, roleswap_dds_RoleAnnouncement_desc, kRoleTopic);
    // Without DDS Security nothing stops it from publishing in robot 1's partitions.
    auto team_pub = dds::make_publisher(p, dds::Qos().partition(sender_partition(1, 1)));
    auto direct_pub = dds::make_publisher(p, dds::Qos().partition(direct_partition(1, 1, 2)));
    auto roles_pub = dds::make_publisher(p, dds::Qos().partition(team_partition(1)));
    auto team_writer = dds::make_writer(team_pub, topic, qos::protocol_writer());
    auto direct_writer = dds::make_writer(direct_pub, topic, qos::protocol_writer());
    auto role_writer = dds::make_writer(roles_pub, roles, qos::role_writer());
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while ((dds::publication_matched(team_writer) < 3 || dds::publication_matched(direct_writer) < 1 ||
            dds::publication_matched(role_writer) < 1) &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(20ms);
    std::this_thread::sleep_for(500ms);  // best-effort samples right at matching may be lost

    Message lock;
    lock.type = MsgType::lock;
    lock.team = 1;
    lock.from = 1;
    lock.attempt = Attempt{1000, 0, 1};
    auto forged = [&](auto change) {
      ProtocolSample s = to_sample(lock, robot_bit(2), 4);
      change(s);
      return s;
    };
    const std::vector<ProtocolSample> samples = {
        forged([](ProtocolSample& s) { s.team = 9; }),                      // wrong team
        forged([](ProtocolSample& s) { s.from = 11; }),                     // unknown robot
        forged([](ProtocolSample& s) {                                      // bad role
          s.type = static_cast<std::uint8_t>(MsgType::ack_lock);
          s.from = 3;
          s.attempt_initiator = 2;
          s.role = 9;
        }),
        forged([](ProtocolSample& s) { s.attempt_initiator = 3; }),         // bad attempt: not the sender's
        forged([](ProtocolSample& s) { s.attempt_initiator = 13; }),        // bad attempt: unknown initiator
        forged([](ProtocolSample& s) { s.type = 77; }),                     // bad type
        forged([](ProtocolSample& s) { s.version = 9; }),                   // bad version
        forged([](ProtocolSample& s) {                                      // robot 3's LOCK in robot 1's partition
          s.from = 3;
          s.attempt_initiator = 3;
        }),
        forged([](ProtocolSample& s) {                                      // plan moving the goalie
          s.type = static_cast<std::uint8_t>(MsgType::swap);
          const std::uint8_t plan[4] = {1, 0, 2, 3};
          for (int r = 0; r < 4; ++r) s.plan[r] = plan[r];
        }),
    };
    for (int round = 0; round < 3; ++round) {
      for (const auto& s : samples) {
        dds_write(team_writer.get(), &s);
        dds_write(direct_writer.get(), &s);
      }
      std::this_thread::sleep_for(20ms);
    }
    Announcement a;
    a.team = 1;
    a.robot = 1;
    a.robots = 4;
    a.counter = 999;
    a.role = 9;  // no such role
    auto bad_role = to_sample(a);
    dds_write(role_writer.get(), &bad_role);
    a.role = 2;
    a.team = 5;
    auto bad_team = to_sample(a);
    dds_write(role_writer.get(), &bad_team);
    std::this_thread::sleep_for(300ms);
  }
  for (auto& r : robots) EXPECT_EQ(r.wait(30s), 0);
  EXPECT_EQ(mon.wait(30s), 0);

  const json r2 = report("t1r2");
  ASSERT_FALSE(r2.is_null());
  const json& rejected = r2["messages"]["rejected"];
  for (const char* reason : {"wrong-team", "unknown-robot", "role-out-of-range", "inconsistent", "bad-type",
                             "bad-version", "bad-assignment", "impersonation"})
    EXPECT_GE(count(rejected, reason), 1u) << reason << " in " << rejected;
  // Nothing forged reached the core: with no swap initiated, the core received nothing at all.
  EXPECT_EQ(r2["messages"]["received"].get<int>(), 0) << r2["messages"];
  EXPECT_EQ(r2["role"].get<int>(), 2);
  EXPECT_EQ(r2["phase"], "idle");
  const json m = report("monitor1");
  ASSERT_FALSE(m.is_null());
  EXPECT_GE(count(m["rejected"], "role-out-of-range"), 1u) << m["rejected"];
  EXPECT_GE(count(m["rejected"], "wrong-team"), 1u) << m["rejected"];
  EXPECT_EQ(m["conflicts"].get<int>(), 0);
}

TEST_F(ProcessTest, TheDomainRunsWithTheLoopbackConfiguration) {
  // Add a tracing fragment to the robot's configuration and read back what Cyclone applied: the
  // library's own loopback settings (source {0}), not defaults from anywhere else.
  const std::string trace = path("trace.log");
  {
    std::ofstream extra(path("trace.xml"));
    extra << "<CycloneDDS><Domain Id=\"any\"><Tracing><Verbosity>config</Verbosity><OutputFile>" << trace
          << "</OutputFile></Tracing></Domain></CycloneDDS>";
  }
  unsetenv("CYCLONEDDS_URI");  // whatever the environment says, the library hands its own configuration
  ChildProcess p({ROLESWAP_ROBOT_PATH, "--domain", std::to_string(test_domain(7)), "--id", "0", "--robots", "2", "--seconds", "0.3", "-q",
                  "--dds-config-add", path("trace.xml")},
                 path("robot.log"));
  EXPECT_EQ(p.wait(20s), 0);
  std::ifstream in(trace);
  ASSERT_TRUE(in) << "no trace written";
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* applied : {"Domain/General/Interfaces/NetworkInterface[@address]: 127.0.0.1 {0}",
                              "Domain/General/AllowMulticast/#text: false {0}",
                              "Domain/Discovery/Peers/Peer[@Address]: 127.0.0.1 {0}",
                              "Domain/Discovery/MaxAutoParticipantIndex/#text: 50 {0}"})
    EXPECT_NE(text.find(applied), std::string::npos) << applied;
}

TEST_F(ProcessTest, BadArgumentsExitWithTwo) {
  const std::vector<std::vector<std::string>> bad = {
      {ROLESWAP_ROBOT_PATH, "--id", "1", "--loss", "2"},
      {ROLESWAP_ROBOT_PATH, "--id", "1", "--delay-ms", "9..3"},
      {ROLESWAP_ROBOT_PATH, "--id", "5", "--robots", "4"},
      {ROLESWAP_ROBOT_PATH, "--id", "1", "--variant", "optimistic"},
      {ROLESWAP_ROBOT_PATH, "--id", "1", "--domain", "240"},
      {ROLESWAP_ROBOT_PATH, "--robots", "4"},
      {ROLESWAP_ROBOT_PATH, "--id", "1", "--no-such-flag"},
      {ROLESWAP_MONITOR_PATH, "--robots", "40"},
  };
  for (const auto& args : bad) {
    ChildProcess p(args, path("bad.log"));
    EXPECT_EQ(p.wait(10s), 2) << args.back();
  }
}
