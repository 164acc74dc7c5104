// Chaos matches: the ChaosBus on the shared fault model, the invariant monitor, the Hammerheads team
// (real behaviours and the real protocol) in short matches, and roleswap-sim's --chaos/--matches.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "roleswap/sim/chaos_bus.hpp"
#include "roleswap/sim/hammerheads.hpp"
#include "roleswap/sim/match.hpp"
#include "roleswap/sim/monitor.hpp"
#include "roleswap/sim/recorder.hpp"
#include "test_domain.hpp"

namespace roleswap::sim {
namespace {

namespace bh = roleswap::behaviours;

// Pinned seeds, found with roleswap-sim --matches (any change to the simulator or the behaviours may
// move them; re-find with e.g. roleswap-sim --home hammerheads --away chase --seconds 60 --chaos hostile
// --variant paper-rollback --policy utility --matches 16 --jobs 2 --seed 200, "breaches" > 0).
constexpr std::uint64_t kHardenedSeed = 1;
constexpr std::uint64_t kRollbackSeed = 208;
constexpr double kRollbackSeconds = 60;

Message msg(RobotId from, RobotId to, std::uint8_t tag) {
  Message m;
  m.from = from;
  m.to = to;
  m.topic = "test";
  m.payload = {tag, static_cast<std::uint8_t>(from)};
  return m;
}

// Sends a fixed traffic pattern for 2 s of 10 ms ticks and returns what each robot received.
std::vector<std::vector<std::pair<TimeUs, std::vector<std::uint8_t>>>> traffic(ChaosBus& bus) {
  std::vector<std::vector<std::pair<TimeUs, std::vector<std::uint8_t>>>> got(4);
  std::vector<Message> inbox;
  for (TimeUs t = 0; t <= 2'000'000; t += 10'000) {
    for (RobotId r = 0; r < 4; ++r) {
      inbox.clear();
      bus.receive(r, t, inbox);
      for (const Message& m : inbox) {
        EXPECT_LT(m.sent, t);  // never delivered in the tick it was sent
        got[r].emplace_back(t, m.payload);
      }
    }
    const auto tag = static_cast<std::uint8_t>(t / 10'000);
    bus.send(msg(static_cast<RobotId>(tag % 4), kNoRobot, tag), t);  // broadcast
    bus.send(msg(1, 2, tag), t);                                      // unicast
  }
  return got;
}

TEST(ChaosBus, SameSeedSameDeliveriesOtherSeedOthers) {
  const fuzz::FaultConfig cfg = chaos_config(ChaosPreset::hostile, 4);
  ChaosBus a(4, cfg, 42), b(4, cfg, 42), c(4, cfg, 43);
  const auto ga = traffic(a), gb = traffic(b), gc = traffic(c);
  EXPECT_EQ(ga, gb);
  EXPECT_EQ(a.digest(), b.digest());
  EXPECT_NE(a.digest(), c.digest());
  EXPECT_NE(ga, gc);
}

TEST(ChaosBus, PresetsLoseWhatTheySay) {
  for (auto [preset, lo, hi] : {std::tuple{ChaosPreset::none, 0.0, 0.0}, std::tuple{ChaosPreset::lossy, 0.15, 0.25},
                                std::tuple{ChaosPreset::hostile, 0.40, 0.60}}) {
    ChaosBus bus(4, chaos_config(preset, 4), 7);
    traffic(bus);
    const BusCounters c = bus.counters();
    ASSERT_EQ(c.sent, 402u);
    const double copies = 402.0 / 2 * (3 + 1);  // a broadcast reaches 3 robots, a unicast 1
    const double lost = static_cast<double>(c.dropped) / copies;
    EXPECT_GE(lost, lo) << to_string(preset);
    EXPECT_LE(lost, hi) << to_string(preset);
  }
}

TEST(ChaosBus, OverridesAndTheirErrors) {
  const auto d = parse_delay_range("5..40");
  ASSERT_TRUE(d);
  const fuzz::FaultConfig c = apply_overrides(chaos_config(ChaosPreset::lossy, 4), {0.3, d});
  EXPECT_DOUBLE_EQ(c.loss, 0.3);
  EXPECT_EQ(c.min_delay_us, 5'000);
  EXPECT_EQ(c.jitter_us, 35'000);
  EXPECT_EQ(c.mean_extra_delay_us, 0);
  for (const char* bad : {"5", "..", "a..b", "40..5", "-1..3", "1..20000", "1..2x"})
    EXPECT_FALSE(parse_delay_range(bad)) << bad;
  EXPECT_THROW(apply_overrides(chaos_config(ChaosPreset::none, 4), {1.5, std::nullopt}), std::invalid_argument);
  EXPECT_THROW(ChaosBus(5, chaos_config(ChaosPreset::none, 4), 1), std::invalid_argument);
}

TEST(Monitor, CatchesAnInjectedDoubleRoleAndMeasuresIt) {
  InvariantMonitor m(4);
  std::array<RobotSample, 4> s{};
  for (RobotId r = 0; r < 4; ++r) s[r].role = r;
  m.check(0, s);
  EXPECT_FALSE(m.breached());
  s[2].role = 3;  // robots 2 and 3 both forward
  m.check(50'000, s);
  m.check(150'000, s);
  s[2].role = kNoRole;
  m.check(200'000, s);
  ASSERT_TRUE(m.breached());
  EXPECT_TRUE(m.stop_requested());
  EXPECT_EQ(m.first_breach_at(), 50'000);
  const MonitorReport& r = m.report();
  EXPECT_EQ(r.double_role_moments, 1u);
  EXPECT_NEAR(r.double_role_seconds, 0.15, 1e-9);
  ASSERT_FALSE(r.breaches.empty());
  EXPECT_EQ(r.breaches[0].kind, BreachKind::double_role);
  EXPECT_EQ(r.breaches[0].robot, 2);  // the lower-numbered holder first
  EXPECT_EQ(r.breaches[0].other, 3);
  m.check(1'200'000, s);
  EXPECT_NEAR(r.roleless_seconds[2], 1.0, 1e-9);
}

TEST(Monitor, ClaimsAgainstTheHierarchyAndLocksPastTheBound) {
  MonitorOptions o;
  o.stop_on_breach = false;
  o.lock_bound_us = 1'000'000;
  InvariantMonitor m(4, o);
  std::array<RobotSample, 4> s{};
  for (RobotId r = 0; r < 4; ++r) s[r].role = r;
  s[1].claims_ball = s[3].claims_ball = true;  // two claims, neither knowing of the other: measured only
  m.check(0, s);
  m.check(100'000, s);
  EXPECT_FALSE(m.breached());
  EXPECT_NEAR(m.report().claim_overlap_seconds, 0.1, 1e-9);
  s[3].outranking_claim = 1;  // the forward knows the halfback claims, and claims anyway
  m.check(200'000, s);
  EXPECT_EQ(m.report().claim_breaches, 1u);
  s[3].outranking_claim = kNoRobot;
  s[2].phase = Phase::locked;
  s[2].attempt = Attempt{5, 0, 1};
  m.check(300'000, s);
  m.check(1'200'000, s);
  EXPECT_EQ(m.report().lock_breaches, 0u);
  m.check(1'400'000, s);
  EXPECT_EQ(m.report().lock_breaches, 1u);
  EXPECT_FALSE(m.stop_requested());  // measuring only
}

TEST(Coordination, PayloadsRoundTripAndMalformedOnesAreRefused) {
  const bh::CoordinationMessage in[] = {bh::PositionMessage{123, 2, bh::Vec2(1.5, -0.25), 0.5, 3},
                                        bh::HaveBallMessage{456, 2, true, 1},
                                        bh::GoalieMessage{789, 2, bh::GoalieAction::entering, bh::Side::right}};
  for (const auto& c : in) {
    Message m = encode_coordination(c);
    m.from = 2;
    const auto out = decode_coordination(m);
    ASSERT_TRUE(out);
    EXPECT_EQ(out->index(), c.index());
    EXPECT_EQ(bh::sent_at(*out), bh::sent_at(c));
    Message bad = m;
    bad.payload.pop_back();
    EXPECT_FALSE(decode_coordination(bad));
    bad = m;
    bad.from = 1;  // envelope and payload disagree
    EXPECT_FALSE(decode_coordination(bad));
  }
  Message junk;
  junk.payload = {9, 9, 9};
  EXPECT_FALSE(decode_coordination(junk));
}

MatchConfig config(double seconds, std::uint64_t seed) {
  MatchConfig c;
  c.seconds = seconds;
  c.seed = seed;
  return c;
}

struct Played {
  SwapCounters swaps;
  MonitorReport monitor;
  HammerheadsStats stats;
};

Played play(const HammerheadsOptions& o, double seconds, std::uint64_t seed) {
  // The team seed as roleswap-sim derives it, so that `roleswap-sim --seed S` replays the test.
  auto home = std::make_unique<HammerheadsTeam>(4, derive_seed(seed, 0, Stream::team), o);
  HammerheadsTeam* h = home.get();
  Match m(config(seconds, seed), std::move(home), TeamRegistry::instance().make("chase", 4, derive_seed(seed, 1, Stream::team)));
  m.run();
  return {h->swaps(), h->monitor().report(), h->stats()};
}

TEST(Hammerheads, HardenedTeamSwapsRolesUnderLossyChaosWithoutABreach) {
  HammerheadsOptions o;
  o.variant = Variant::hardened;
  o.policy = bh::PolicyKind::utility;
  o.chaos = chaos_config(ChaosPreset::lossy, 4);
  o.monitor.stop_on_breach = false;  // count, so that the assertion says how many
  const Played p = play(o, 40, kHardenedSeed);
  EXPECT_GT(p.swaps.committed, 0u);
  EXPECT_EQ(p.monitor.double_role_moments, 0u);
  EXPECT_EQ(p.monitor.claim_breaches, 0u);
  EXPECT_EQ(p.monitor.lock_breaches, 0u);
  EXPECT_GT(p.monitor.checks, 1000u);
  EXPECT_GT(p.stats.protocol_received, 0u);
  EXPECT_EQ(p.stats.decode_rejected, 0u);
}

TEST(Hammerheads, TheRecordingHoldsEveryProtocolMessageIncludingTimerResends) {
  // Protocol messages sent from the tick hook (timer resends, replies to received messages) are
  // recorded as well as those sent from a control step: the replay shows the whole exchange.
  HammerheadsOptions o;
  o.policy = bh::PolicyKind::utility;
  o.chaos = chaos_config(ChaosPreset::lossy, 4);
  auto home = std::make_unique<HammerheadsTeam>(4, derive_seed(kHardenedSeed, 0, Stream::team), o);
  HammerheadsTeam* h = home.get();
  Match m(config(20, kHardenedSeed), std::move(home), TeamRegistry::instance().make("chase", 4, derive_seed(kHardenedSeed, 1, Stream::team)));
  Recorder rec;
  m.attach_recorder(&rec, 0.5);
  m.run();
  const auto j = rec.to_json();
  std::uint64_t protocol = 0;
  for (const auto& msg : j["messages"])
    if (msg[1] == 0 && msg[4] == "roleswap") ++protocol;
  EXPECT_GT(h->swaps().attempted, 0u);
  EXPECT_EQ(protocol, h->stats().protocol_sent);
}

TEST(Hammerheads, PaperRollbackUnderHostileChaosHoldsARoleTwice) {
  HammerheadsOptions o;
  o.variant = Variant::paper_rollback;
  o.policy = bh::PolicyKind::utility;
  o.chaos = chaos_config(ChaosPreset::hostile, 4);
  o.monitor.stop_on_breach = false;
  const Played p = play(o, kRollbackSeconds, kRollbackSeed);
  EXPECT_GE(p.monitor.double_role_moments, 1u);
  EXPECT_GT(p.monitor.double_role_seconds, 0.0);
}

TEST(Hammerheads, TheBaselineHasNoProtocolAndTwoForwards) {
  HammerheadsOptions o;
  o.style_2000 = true;
  HammerheadsTeam t(4, 1, o);
  EXPECT_FALSE(t.uses_protocol());
  EXPECT_EQ(t.role(0), "goalie");
  EXPECT_EQ(t.role(1), "halfback");
  EXPECT_EQ(t.role(2), "forward");
  EXPECT_EQ(t.role(3), "forward");
  EXPECT_THROW(HammerheadsTeam(3, 1, HammerheadsOptions{}), std::invalid_argument);
  EXPECT_THROW(features_without("avoidance,teleport"), std::invalid_argument);
  EXPECT_FALSE(features_without("claiming").ball_claiming);
}

// --- roleswap-sim

int run_cli(const std::string& args, const std::string& out = "/dev/null") {
  const std::string cmd = std::string(ROLESWAP_SIM_CLI) + " " + args + " >" + out + " 2>/dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::filesystem::path scratch() {
  const auto dir = std::filesystem::temp_directory_path() / ("roleswap_chaos_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(Cli, ChaosOptionsRejectBadValuesWithExitCode2) {
  EXPECT_EQ(run_cli("--chaos storm --seconds 1"), 2);
  EXPECT_EQ(run_cli("--variant paper --seconds 1"), 2);
  EXPECT_EQ(run_cli("--policy random --seconds 1"), 2);
  EXPECT_EQ(run_cli("--loss 1.5 --seconds 1"), 2);
  EXPECT_EQ(run_cli("--delay-ms 40..5 --seconds 1"), 2);
  EXPECT_EQ(run_cli("--delay-ms 5 --seconds 1"), 2);
  EXPECT_EQ(run_cli("--disable teleport --seconds 1"), 2);
  EXPECT_EQ(run_cli("--jobs 2 --seconds 1"), 2);
  EXPECT_EQ(run_cli("--matches 0 --seconds 1"), 2);
  EXPECT_EQ(run_cli("--matches 2 --record x.html --seconds 1"), 2);
  EXPECT_EQ(run_cli("--home hammerheads --robots 3 --seconds 1"), 2);
}

TEST(Cli, MatchesWriteOneLinePerMatchInSeedOrderAndASummary) {
  const auto out = scratch() / "campaign.jsonl";
  ASSERT_EQ(run_cli("--home hammerheads --away hammerheads-2000 --chaos lossy --seconds 2 --seed 5 --matches 3 --jobs 2",
                    out.string()),
            0);
  std::ifstream in(out);
  std::vector<nlohmann::json> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(nlohmann::json::parse(l));
  ASSERT_EQ(lines.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(lines[i]["seed"], 5 + i);
    EXPECT_EQ(lines[i]["chaos_preset"], "lossy");
    EXPECT_TRUE(lines[i]["hammerheads"]["home"]["monitor"]["enabled"].get<bool>());
    EXPECT_FALSE(lines[i]["hammerheads"]["away"]["monitor"]["enabled"].get<bool>());
  }
  const auto& s = lines[3]["summary"];
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["matches"], 3);
  EXPECT_EQ(s["breaches"], 0);
  for (const char* k : {"attempted", "committed", "aborted", "rolled_back"}) EXPECT_TRUE(s["swaps"].contains(k));
  const auto& gd = s["metrics"]["goal_difference"];
  EXPECT_EQ(gd["n"], 3);
  EXPECT_LE(gd["ci95"][0].get<double>(), gd["mean"].get<double>());
  EXPECT_GE(gd["ci95"][1].get<double>(), gd["mean"].get<double>());
  EXPECT_TRUE(s["metrics"].contains("roleless_seconds_home"));
  EXPECT_TRUE(s["metrics"].contains("wasted_travel_home"));
}

TEST(Cli, ABreachStopsTheRunWithTheTickTheSeedAndAReplay) {
  const auto dir = scratch() / "breach";
  const auto out = scratch() / "breach.json";
  ASSERT_EQ(run_cli("--home hammerheads --seconds 5 --seed 9 --inject-double-role 1.5 --breach-dir " + dir.string(),
                    out.string()),
            3);
  std::ifstream in(out);
  const auto report = nlohmann::json::parse(in);
  ASSERT_TRUE(report.contains("stopped"));
  const double tick = report["stopped"]["tick"].get<double>();
  EXPECT_GE(tick, 1.5);
  EXPECT_LT(tick, 1.6);
  EXPECT_LT(report["sim_seconds"].get<double>(), 1.7);  // stopped, not played to the end
  EXPECT_TRUE(std::filesystem::exists(dir / "breach-seed9.html"));
  std::ifstream info_in(dir / "breach-seed9.json");
  const auto info = nlohmann::json::parse(info_in);
  EXPECT_EQ(info["seed"], 9);
  EXPECT_NE(info["command"].get<std::string>().find("--inject-double-role"), std::string::npos);
  EXPECT_EQ(info["breaches"][0]["kind"], "double-role");
  // The paper's variants measure instead of stopping (by default).
  EXPECT_EQ(run_cli("--home hammerheads --variant paper-resend --seconds 2 --inject-double-role 1 --breach-dir " + dir.string()), 0);
}

}  // namespace
}  // namespace roleswap::sim

#ifdef ROLESWAP_SIM_DDS
namespace roleswap::sim {
namespace {
// The DDS mode: the protocol over real Cyclone DDS on loopback (the transport's loopback-only
// configuration), one participant per robot. Without chaos it commits the same swaps as the sim bus.
TEST(Dds, ProtocolOverRealDdsCommitsSwapsWithoutABreach) {
  const auto out = scratch() / "dds.json";
  ASSERT_EQ(run_cli("--home hammerheads --away chase --seconds 30 --seed 3 --chaos none --policy utility --dds "
                    "--dds-domain " + std::to_string(test_domain(16)) + " --json " + out.string()),
            0);
  std::ifstream in(out);
  const auto r = nlohmann::json::parse(in);
  EXPECT_GT(r["teams"]["home"]["swaps"]["committed"].get<int>(), 0);
  EXPECT_EQ(r["breaches"], 0);
  const auto& p = r["hammerheads"]["home"]["protocol"];
  EXPECT_GT(p["received"].get<int>(), 0);
  EXPECT_EQ(p["decode_rejected"], 0);
  EXPECT_EQ(run_cli("--home hammerheads --seconds 1 --dds --matches 2"), 2);
}

// The DDS mode with DDS Security: each robot's participant runs with its own identity and grant
// (made by `roleswap-robot keys`), on the loopback configuration.
TEST(Dds, SecureDdsModeCommitsSwapsWithoutABreach) {
  const auto keys = scratch() / "dds-keys";
  std::filesystem::remove_all(keys);
  ASSERT_EQ(std::system((std::string("'") + ROLESWAP_ROBOT_PATH + "' keys --team 1 --robots 4 --out '" +
                         keys.string() + "' >/dev/null").c_str()),
            0);
  const auto out = scratch() / "dds-secure.json";
  ASSERT_EQ(run_cli("--home hammerheads --away chase --seconds 60 --seed 3 --chaos none --policy utility --dds "
                    "--dds-domain " + std::to_string(test_domain(17)) + " --secure " + keys.string() + " --json " + out.string()),
            0);
  std::ifstream in(out);
  const auto r = nlohmann::json::parse(in);
  EXPECT_GT(r["teams"]["home"]["swaps"]["committed"].get<int>(), 0);
  EXPECT_EQ(r["breaches"], 0);
  const auto& p = r["hammerheads"]["home"]["protocol"];
  EXPECT_GT(p["received"].get<int>(), 0);
  EXPECT_EQ(p["decode_rejected"], 0);
  EXPECT_EQ(run_cli("--home hammerheads --seconds 1 --dds --secure " + (scratch() / "nowhere").string()), 2);
  EXPECT_EQ(run_cli("--home hammerheads --seconds 1 --secure " + keys.string()), 2);  // needs --dds
  std::filesystem::remove_all(keys);
}
}  // namespace
}  // namespace roleswap::sim
#endif
