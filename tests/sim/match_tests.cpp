// Matches: determinism, integrity over play, the referee's rules, sensing, the team interface, the
// report, the recorder and the command-line tool.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "roleswap/sim/match.hpp"
#include "roleswap/sim/recorder.hpp"
#include "roleswap/sim/teams.hpp"

namespace roleswap::sim {
namespace {

std::unique_ptr<TeamController> team(const std::string& name, int size = 4) {
  return TeamRegistry::instance().make(name, size, 0);
}

MatchConfig config_with(double seconds, std::uint64_t seed) {
  MatchConfig c;
  c.seconds = seconds;
  c.seed = seed;
  return c;
}

TEST(Match, SameSeedSameStateHashAfterAMinuteOfPlay) {
  auto play = [](std::uint64_t seed) {
    Match m(config_with(60, seed), team("basic"), team("chase"));
    m.run();
    return std::make_pair(m.state_hash(), to_json(m.report(), m.config()));
  };
  auto [h1, r1] = play(7);
  auto [h2, r2] = play(7);
  auto [h3, r3] = play(8);
  EXPECT_EQ(h1, h2);
  EXPECT_NE(h1, h3);
  for (auto* r : {&r1, &r2})
    for (const char* k : {"wall_seconds", "real_time_factor", "cpu_seconds", "real_time_factor_cpu"}) r->erase(k);
  EXPECT_EQ(r1.dump(), r2.dump());
  EXPECT_EQ(r1["integrity"]["nan"], 0);
}

TEST(Match, ShortFourAgainstFourMatchHasNoIntegrityEvent) {
  for (std::uint64_t seed : {1, 2, 3}) {
    Match m(config_with(30, seed), team("basic"), team("chase"));
    m.run();
    const MatchReport r = m.report();
    EXPECT_EQ(r.integrity.total(), 0u) << "seed " << seed << ": nan " << r.integrity.nan << " flipped "
                                       << r.integrity.flipped << " ball_out " << r.integrity.ball_out
                                       << " hitch " << r.integrity.hitch_past_stop;
    EXPECT_DOUBLE_EQ(r.sim_seconds, 30.0);
    EXPECT_GT(r.teams[0].distance + r.teams[1].distance, 10.0);  // the robots did play
    const double total = r.teams[0].possession + r.teams[1].possession + r.possession_contested + r.possession_free;
    EXPECT_NEAR(total, 1.0, 1e-9);
  }
}

TEST(Referee, GoalIsCountedAndPlayRestartsWithAKickoff) {
  Match m(config_with(5, 1), team("idle"), team("idle"));
  m.world().place_ball(4.0, 0.7, 2.0, 0);  // beside the away goalie, into the goal
  m.run_for(1.0);
  const MatchReport r = m.report();
  EXPECT_EQ(r.teams[0].goals, 1);
  EXPECT_EQ(r.teams[1].goals, 0);
  ASSERT_EQ(r.goals.size(), 1u);
  EXPECT_EQ(r.goals[0].scorer, TeamSide::home);
  EXPECT_EQ(r.referee.kickoffs, 2u);
  EXPECT_NEAR(m.world().ball().x, 0.0, 0.01);  // ball back on the centre spot
  EXPECT_NEAR(m.world().robot(4 + 3).pose.x, 0.5, 0.02);  // away (conceded) takes the kick-off
}

TEST(Referee, NoProgressPutsTheBallOnTheNearestFreeSpot) {
  MatchConfig c = config_with(20, 1);
  c.referee.no_progress_seconds = 5;
  Match m(c, team("idle"), team("idle"));
  m.world().place_ball(-1.7, 1.2);  // nearest spot: (-2.5, 1.5)
  m.run_for(4.9);
  EXPECT_EQ(m.report().referee.no_progress_restarts, 0u);
  m.run_for(0.3);
  EXPECT_EQ(m.report().referee.no_progress_restarts, 1u);
  EXPECT_NEAR(m.world().ball().x, -2.5, 0.01);
  EXPECT_NEAR(m.world().ball().y, 1.5, 0.01);
}

TEST(Referee, SecondDefenderOverTenSecondsIsCounted) {
  Match m(config_with(30, 1), team("idle"), team("idle"));
  // Home robots 0 and 1 both in the home penalty area.
  m.world().place_robot(1, {-4.0, 1.0, 0});
  m.run_for(9.5);
  EXPECT_EQ(m.report().teams[0].second_defender.violations, 0u);
  m.run_for(1.0);
  MatchReport r = m.report();
  EXPECT_EQ(r.teams[0].second_defender.violations, 1u);
  EXPECT_NEAR(r.teams[0].second_defender.seconds, 10.5, 0.01);
  EXPECT_EQ(r.teams[1].second_defender.violations, 0u);
  m.run_for(5.0);  // one violation per stay, not one per step
  EXPECT_EQ(m.report().teams[0].second_defender.violations, 1u);
}

TEST(Report, GoalUnguardedAndInterferenceAreMeasured) {
  Match m(config_with(10, 1), team("idle"), team("idle"));
  m.world().place_robot(4, {2.0, 1.6, 0});  // away's goalie leaves its goal
  m.world().place_robot(1, {-2.5, -0.5, 0});  // two home robots side by side (robot 2 at -2.5,-1)
  m.run_for(2.0);
  const MatchReport r = m.report();
  EXPECT_NEAR(r.teams[1].goal_unguarded, 2.0, 0.01);
  EXPECT_NEAR(r.teams[0].goal_unguarded, 0.0, 1e-9);
  EXPECT_NEAR(r.teams[0].interference, 2.0, 0.01);
  EXPECT_NEAR(r.teams[1].interference, 0.0, 1e-9);
}

// A controller that records what it perceives and drives as told.
class Probe : public RobotController {
 public:
  std::vector<Perception> seen;
  std::vector<std::vector<Message>> inboxes;
  WheelCommand drive{};
  bool talk = false;
  ControlOutput control(const Perception& p) override {
    seen.push_back(p);
    inboxes.emplace_back(p.inbox.begin(), p.inbox.end());
    ControlOutput out;
    out.wheels = drive;
    if (talk) out.outbox.push_back(Message{kNoRobot, kNoRobot, 0, "hello", {1, 2, 3}});
    return out;
  }
  std::string role() const override { return "probe"; }
};

struct ProbeTeam {
  std::vector<Probe*> probes;
  std::unique_ptr<TeamController> team;
  explicit ProbeTeam(int size) {
    std::vector<std::unique_ptr<RobotController>> robots;
    for (int i = 0; i < size; ++i) {
      auto p = std::make_unique<Probe>();
      probes.push_back(p.get());
      robots.push_back(std::move(p));
    }
    team = std::make_unique<Team>("probe", std::move(robots));
  }
};

TEST(Sensing, CameraSeesOnlyInsideItsFieldOfViewAndRange) {
  MatchConfig c = config_with(5, 3);
  c.sensors.miss_probability = 0;
  ProbeTeam home(4);
  Probe* p0 = home.probes[0];
  Match m(c, std::move(home.team), team("idle"));
  // Robot 0 at (-3.95, 0) facing +x. Ball 1 m ahead: seen, about 1 m away, bearing about 0.
  m.world().place_ball(-2.95, 0);
  m.run_for(0.2);
  ASSERT_FALSE(p0->seen.empty());
  ASSERT_TRUE(p0->seen.back().ball.has_value());
  EXPECT_NEAR(p0->seen.back().ball->range, 1.0, 0.25);
  EXPECT_NEAR(p0->seen.back().ball->bearing, 0.0, 0.15);
  EXPECT_TRUE(p0->seen.back().opponent_goal.has_value());  // 9 m away straight ahead
  EXPECT_FALSE(p0->seen.back().own_goal.has_value());      // behind it
  // Ball 60 degrees off the heading: outside a 100 degree field of view.
  m.world().place_ball(-3.95 + std::cos(1.05), std::sin(1.05));
  p0->seen.clear();
  m.run_for(0.2);
  for (const Perception& p : p0->seen) EXPECT_FALSE(p.ball.has_value());
  // Ball 3.5 m ahead: out of range.
  m.world().place_ball(-0.45, 0.0);
  p0->seen.clear();
  m.run_for(0.2);
  for (const Perception& p : p0->seen) EXPECT_FALSE(p.ball.has_value());
}

TEST(Sensing, PerceptionIsInTheTeamFrameForBothTeams) {
  ProbeTeam home(4), away(4);
  Probe* h0 = home.probes[0];
  Probe* a0 = away.probes[0];
  Match m(config_with(2, 1), std::move(home.team), std::move(away.team));
  m.run_for(0.1);
  ASSERT_FALSE(h0->seen.empty());
  ASSERT_FALSE(a0->seen.empty());
  // Both goalies think they stand in front of their own goal at -x, facing +x.
  for (const Probe* p : {h0, a0}) {
    EXPECT_NEAR(p->seen.back().odometry.x, -3.95, 0.01);
    EXPECT_NEAR(p->seen.back().odometry.y, 0.0, 0.01);
    EXPECT_NEAR(p->seen.back().odometry.theta, 0.0, 0.01);
    EXPECT_TRUE(p->seen.front().kickoff);
  }
  EXPECT_EQ(a0->seen.back().side, TeamSide::away);
}

TEST(Sensing, OdometryDriftsButTracksTheRobot) {
  ProbeTeam home(4);
  for (Probe* p : home.probes) p->drive = {0.3, 0.35};
  Match m(config_with(10, 5), std::move(home.team), team("idle"));
  m.run_for(6.0);
  for (int i = 0; i < 4; ++i) {
    const Pose2 truth = m.world().robot(i).pose;
    const Pose2 est = m.odometry(i);
    const double err = std::hypot(truth.x - est.x, truth.y - est.y);
    EXPECT_LT(err, 0.25) << "robot " << i;  // a couple of metres driven
    EXPECT_GT(err, 1e-4) << "robot " << i;  // but it does drift
  }
}

TEST(TeamInterface, MessagesReachTeammatesAtTheirNextTick) {
  ProbeTeam home(4);
  home.probes[0]->talk = true;
  Probe* p1 = home.probes[1];
  Probe* p0 = home.probes[0];
  Match m(config_with(2, 1), std::move(home.team), team("idle"));
  m.run_for(0.5);
  std::size_t got = 0;
  for (const auto& inbox : p1->inboxes)
    for (const Message& msg : inbox) {
      EXPECT_EQ(msg.from, 0);
      EXPECT_EQ(msg.topic, "hello");
      EXPECT_EQ(msg.payload, (std::vector<std::uint8_t>{1, 2, 3}));
      ++got;
    }
  EXPECT_GE(got, 8u);
  for (const auto& inbox : p0->inboxes) EXPECT_TRUE(inbox.empty());  // never to itself
  const MatchReport r = m.report();
  // Every copy is delivered but those of the last tick's message, still in flight.
  EXPECT_LE(r.teams[0].messages.delivered, 3 * r.teams[0].messages.sent);
  EXPECT_GE(r.teams[0].messages.delivered + 3, 3 * r.teams[0].messages.sent);
  EXPECT_EQ(r.teams[0].messages.dropped, 0u);
}

TEST(TeamInterface, TickHookRunsOncePerTeamTickAndSwapCountersAreReported) {
  std::vector<std::unique_ptr<RobotController>> robots;
  for (int i = 0; i < 4; ++i) robots.push_back(std::make_unique<IdleController>());
  auto t = std::make_unique<Team>("hooked", std::move(robots));
  int ticks = 0;
  t->set_tick_hook([&ticks](TimeUs) { ++ticks; });
  t->set_swap_counters([] { return SwapCounters{3, 2, 1, 0}; });
  MatchConfig c = config_with(1, 1);
  c.stagger_control = false;
  Match m(c, std::move(t), team("idle"));
  m.run();
  EXPECT_EQ(ticks, 20);  // 1 s at 20 Hz
  const auto j = to_json(m.report(), m.config());
  EXPECT_EQ(j["swaps"]["attempted"], 3);
  EXPECT_EQ(j["swaps"]["committed"], 2);
  EXPECT_EQ(j["swaps"]["aborted"], 1);
  EXPECT_EQ(j["swaps"]["rolled_back"], 0);
}

TEST(Match, ObserverCanStopTheRunAndSeesRoles) {
  Match m(config_with(10, 1), team("basic"), team("chase"));
  int calls = 0;
  m.set_observer([&calls](const Match& match) {
    ++calls;
    return match.world().time() < 1.0;
  });
  m.run();
  EXPECT_TRUE(m.stopped());
  EXPECT_EQ(calls, 1000);
  EXPECT_NEAR(m.world().time(), 1.0, 1e-9);
  EXPECT_EQ(m.role(0), "goalie");
  EXPECT_EQ(m.role(4), "chaser");
}

TEST(Sensing, BumpIsReportedWhenTheDriveUnitTouchesAWall) {
  ProbeTeam home(4);
  Probe* p1 = home.probes[1];
  p1->drive = {0.4, 0.4};
  Match m(config_with(10, 1), std::move(home.team), team("idle"));
  m.world().place_robot(1, {0.0, 1.9, 1.5707963267948966});  // facing the side wall, 0.6 m from it
  m.run_for(3.0);
  bool bumped = false;
  for (const Perception& p : p1->seen) bumped = bumped || p.bumped;
  EXPECT_TRUE(bumped);
  EXPECT_FALSE(p1->seen.front().bumped);
}

TEST(TeamInterface, RegistryRejectsUnknownNames) {
  EXPECT_THROW(TeamRegistry::instance().make("no-such-team", 4, 0), std::invalid_argument);
  EXPECT_TRUE(TeamRegistry::instance().contains("chase"));
  EXPECT_TRUE(TeamRegistry::instance().contains("basic"));
  EXPECT_THROW(Match(config_with(1, 1), team("idle", 3), team("idle")), std::invalid_argument);
}

TEST(Report, JsonHasTheDocumentedFields) {
  Match m(config_with(2, 1), team("basic"), team("chase"));
  m.run();
  const auto j = to_json(m.report(), m.config());
  for (const char* key : {"goals", "possession", "interference", "goal_unguarded", "role_changes", "swaps",
                          "integrity", "sim_seconds", "wall_seconds", "real_time_factor", "second_defender",
                          "referee", "state_hash"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* key : {"nan", "flipped", "ball_out", "hitch_past_stop"}) EXPECT_TRUE(j["integrity"].contains(key));
  for (const char* key : {"attempted", "committed", "aborted", "rolled_back"}) EXPECT_TRUE(j["swaps"].contains(key));
  EXPECT_EQ(j["role_changes"]["home"], 0);
  EXPECT_DOUBLE_EQ(j["sim_seconds"].get<double>(), 2.0);
}

TEST(Recorder, RecordsFramesMessagesAndEmbedsIntoTheViewer) {
  Match m(config_with(2, 1), team("basic"), team("chase"));
  Recorder rec;
  m.attach_recorder(&rec, 0.1);
  m.run();
  rec.finish(to_json(m.report(), m.config()));
  const auto j = rec.to_json();
  EXPECT_EQ(j["format"], "roleswap-sim-recording");
  EXPECT_EQ(j["frames"].size(), 21u);  // t = 0 and every 0.1 s to 2 s
  EXPECT_EQ(j["frames"][0].size(), 3u + 5u * 8u);
  EXPECT_FALSE(j["messages"].empty());
  const std::string html = viewer_html(j);
  EXPECT_EQ(html.find("__ROLESWAP_RECORDING__"), std::string::npos);
  EXPECT_NE(html.find("\"roleswap-sim-recording\""), std::string::npos);
  EXPECT_NE(viewer_template().find("__ROLESWAP_RECORDING__"), std::string::npos);
  // A "</script>" inside the data must not end the script element.
  nlohmann::json evil = j;
  evil["home"] = "</script><b>";
  EXPECT_EQ(viewer_html(evil).find("</script><b>"), std::string::npos);
}

// --- The command-line tool.

int run_cli(const std::string& args) {
  const std::string cmd = std::string(ROLESWAP_SIM_CLI) + " " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Cli, RejectsBadArgumentsWithExitCode2) {
  EXPECT_EQ(run_cli("--home no-such-team --seconds 1"), 2);
  EXPECT_EQ(run_cli("--away '' --seconds 1"), 2);
  EXPECT_EQ(run_cli("--seconds -3"), 2);
  EXPECT_EQ(run_cli("--seconds abc"), 2);
  EXPECT_EQ(run_cli("--record out.txt --seconds 1"), 2);
  EXPECT_EQ(run_cli("--no-such-option"), 2);
  EXPECT_EQ(run_cli("--seconds 1 --json /nonexistent-dir/report.json"), 2);
  EXPECT_EQ(run_cli("--robots 9 --seconds 1"), 2);
  EXPECT_EQ(run_cli("--list-teams"), 0);
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(Cli, SameSeedSameReportButTheWallClock) {
  const auto dir = std::filesystem::temp_directory_path() / ("roleswap_sim_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto a = dir / "a.json", b = dir / "b.json", rec = dir / "m.json", html = dir / "m.html";
  ASSERT_EQ(run_cli("--seconds 3 --seed 11 --home basic --away chase --json " + a.string()), 0);
  ASSERT_EQ(run_cli("--seconds 3 --seed 11 --home basic --away chase --json " + b.string() + " --record " +
                    rec.string() + " --html " + html.string()),
            0);
  auto ja = read_json(a), jb = read_json(b);
  for (auto* j : {&ja, &jb})
    for (const char* k : {"wall_seconds", "real_time_factor", "cpu_seconds", "real_time_factor_cpu"}) j->erase(k);
  EXPECT_EQ(ja.dump(), jb.dump());
  const auto jr = read_json(rec);
  EXPECT_EQ(jr["frames"].size(), 61u);
  EXPECT_GT(std::filesystem::file_size(html), std::filesystem::file_size(rec));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace roleswap::sim
