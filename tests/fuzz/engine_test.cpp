// The chaos fuzzer: catches the paper's variants (and the explorer's mutants) with shrunk replays
// that reproduce, leaves the hardened variant standing under every fault at 11 robots, and is
// deterministic per seed.
#include "roleswap/fuzz/engine.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include "roleswap/fuzz/report.hpp"
#if __has_include("mutants.hpp")
#include "mutants.hpp"
#define ROLESWAP_HAVE_MUTANTS 1
#endif

namespace roleswap::fuzz {
namespace {

RunOptions lossy(Variant v, std::uint8_t robots, std::uint64_t seed, double loss) {
  RunOptions o;
  o.team.variant = v;
  o.team.robots = o.team.roles = robots;
  o.team.initial = TeamConfig::identity_assignment(robots);
  o.seed = seed;
  o.faults.robots = robots;
  o.faults.seed = seed;
  o.faults.loss = loss;
  return o;
}

RunOptions hostile(std::uint8_t robots, std::uint64_t seed) {
  RunOptions o = lossy(Variant::hardened, robots, seed, 0.3);
  FaultConfig& f = o.faults;
  f.dup = 0.1;
  f.reorder = true;
  f.jitter_us = 3000;
  f.partition_per_s = 0.5;
  f.crash_per_s = 0.2;
  f.max_clock_offset_us = 10'000;
  f.max_drift_ppm = 100;
  return o;
}

template <class NodeT = Node>
RunResult first_violation(RunOptions base, int runs, std::uint64_t* seed_out) {
  for (int i = 0; i < runs; ++i) {
    RunOptions o = base;
    o.seed = o.faults.seed = base.seed + static_cast<std::uint64_t>(i);
    RunResult r = Engine<NodeT>(o).run();
    if (!r.ok()) {
      *seed_out = o.seed;
      return r;
    }
  }
  return {};
}

template <class NodeT = Node>
void expect_caught_with_reproducing_replay(const RunOptions& base, int runs, Violation expected = Violation::none) {
  std::uint64_t seed = 0;
  const RunResult r = first_violation<NodeT>(base, runs, &seed);
  ASSERT_FALSE(r.ok()) << "not caught within " << runs << " runs";
  if (expected != Violation::none) {
    EXPECT_EQ(r.violation, expected) << r.detail;
  }
  const std::vector<Step> shrunk = shrink<NodeT>(base.team, seed, r.trace, r.violation, 20000, base.check);
  std::printf("caught %s at seed %llu (run %llu), %zu recorded steps shrunk to %zu\n", to_string(r.violation),
              static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed - base.seed + 1), r.trace.size(),
              shrunk.size());
  EXPECT_LE(shrunk.size(), r.trace.size());
  EXPECT_LE(shrunk.size(), 40u) << steps_text(base.team, shrunk);
  const ReplayResult again = Engine<NodeT>::replay(base.team, seed, shrunk, base.check);
  EXPECT_EQ(again.violation, r.violation);
  EXPECT_EQ(again.executed.size(), shrunk.size());
  // Through the replay file too.
  const ReplayFile f = parse_replay(replay_json(base.team, seed, r.violation, shrunk, base.faults, r.trace.size()));
  EXPECT_EQ(f.property, r.violation);
  EXPECT_EQ(Engine<NodeT>::replay(f.team, f.seed, f.steps, base.check).violation, r.violation);
  // A mutant of the hardened core: the real core passes the same runs.
  std::uint64_t unused = 0;
  if (base.team.variant == Variant::hardened) {
    EXPECT_TRUE(first_violation<Node>(base, static_cast<int>(seed - base.seed) + 1, &unused).ok())
        << "the real core must pass this configuration";
  }
}

TEST(ChaosFuzzer, CatchesPaperResendUnderLoss) {
  expect_caught_with_reproducing_replay(lossy(Variant::paper_resend, 4, 1, 0.3), 20);
}

TEST(ChaosFuzzer, CatchesPaperRollbackUnderLoss) {
  expect_caught_with_reproducing_replay(lossy(Variant::paper_rollback, 4, 1, 0.3), 20);
}

TEST(ChaosFuzzer, HardenedSurvivesElevenRobotsUnderEveryFault) {
  for (std::uint64_t s = 100; s < 110; ++s) {
    RunOptions o = hostile(11, s);
    const RunResult r = Engine<>(o).run();
    ASSERT_TRUE(r.ok()) << "seed " << s << ": " << to_string(r.violation) << " " << r.detail;
    EXPECT_GT(r.steps, 500u);
    EXPECT_GT(r.swaps.attempted, 0u);
  }
}

TEST(ChaosFuzzer, HardenedLivenessAfterFaultsStop) {
  for (std::uint64_t s = 1; s <= 10; ++s) {
    RunOptions o = hostile(5, s);
    o.liveness = true;
    o.faults.faults_until_us = 2'000'000;
    const RunResult r = Engine<>(o).run();
    ASSERT_TRUE(r.ok()) << "seed " << s << ": " << to_string(r.violation) << " " << r.detail;
  }
}

TEST(ChaosFuzzer, LivenessCatchesARobotLeftRoleless) {
  // Without auto-repair a crash leaves its robot role-less for good: caught as S2 (quiet, incomplete)
  // or, if the team never falls quiet, by the liveness check.
  RunOptions o = hostile(4, 3);
  o.team.timing.auto_repair = false;
  o.faults.loss = 0;
  o.faults.crash_per_s = 2;
  o.liveness = true;
  o.faults.faults_until_us = 2'000'000;
  const RunResult r = Engine<>(o).run();
  EXPECT_TRUE(r.violation == Violation::liveness || r.violation == Violation::S2) << to_string(r.violation);
}

TEST(ChaosFuzzer, SameSeedSameTrace) {
  const RunOptions o = hostile(6, 42);
  const RunResult a = Engine<>(o).run(), b = Engine<>(o).run();
  ASSERT_EQ(a.trace.size(), b.trace.size());
  ASSERT_GT(a.trace.size(), 100u);
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    EXPECT_EQ(a.trace[i].kind, b.trace[i].kind);
    EXPECT_EQ(a.trace[i].at, b.trace[i].at);
    EXPECT_EQ(a.trace[i].msg, b.trace[i].msg);
  }
  EXPECT_EQ(steps_text(o.team, a.trace), steps_text(o.team, b.trace));
  EXPECT_EQ(a.steps, b.steps);
  RunOptions other = o;
  other.seed = other.faults.seed = 43;
  EXPECT_NE(steps_text(o.team, Engine<>(other).run().trace), steps_text(o.team, a.trace));
}

TEST(ChaosFuzzer, ReusedUntracedEngineAgreesWithFreshTracedOne) {
  // The CLI reuses one engine and runs untraced, then re-runs a failing seed traced: both must be
  // the same run as a fresh traced engine's.
  RunOptions first = hostile(6, 50);
  first.record = false;
  Engine<> reused(first);
  for (std::uint64_t s = 50; s < 56; ++s) {
    RunOptions o = hostile(6, s);
    const RunResult fresh = Engine<>(o).run();
    o.record = false;
    reused.reset(o);
    const RunResult untraced = reused.run();
    EXPECT_TRUE(untraced.trace.empty());
    EXPECT_EQ(untraced.steps, fresh.steps) << "seed " << s;
    EXPECT_EQ(untraced.messages, fresh.messages);
    EXPECT_EQ(untraced.swaps.committed, fresh.swaps.committed);
    EXPECT_EQ(untraced.swaps.roleless_robot_seconds, fresh.swaps.roleless_robot_seconds);
    EXPECT_EQ(untraced.coverage, fresh.coverage);
    EXPECT_EQ(untraced.violation, fresh.violation);
  }
  // A paper variant's violation is the same violation untraced and traced.
  RunOptions p = lossy(Variant::paper_rollback, 4, 1, 0.3);
  p.record = false;
  reused.reset(p);
  const RunResult a = reused.run();
  p.record = true;
  reused.reset(p);
  const RunResult b = reused.run();
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.violation, b.violation);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_FALSE(b.trace.empty());
}

TEST(ChaosFuzzer, PriorityScheduleIsDeterministicAndReordersRobots) {
  RunOptions o = hostile(5, 7);
  o.schedule.pct_depth = 4;
  o.schedule.pct_slot_us = 5'000;
  const RunResult a = Engine<>(o).run(), b = Engine<>(o).run();
  ASSERT_TRUE(a.ok()) << a.detail;
  EXPECT_EQ(steps_text(o.team, a.trace), steps_text(o.team, b.trace));
  RunOptions plain = o;
  plain.schedule.pct_depth = 0;
  EXPECT_NE(steps_text(o.team, Engine<>(plain).run().trace), steps_text(o.team, a.trace));
}

TEST(ChaosFuzzerFaultPoints, SitesFireAndTheHardenedCoreSurvives) {
  std::array<std::uint64_t, kFaultSiteCount> hits{};
  for (std::uint64_t s = 200; s < 210; ++s) {
    RunOptions o = hostile(11, s);
    o.fault_points.share = 1.0;
    const RunResult r = Engine<>(o).run();
    ASSERT_TRUE(r.ok()) << "seed " << s << ": " << to_string(r.violation) << " " << r.detail;
    EXPECT_EQ(r.fault_sites_on, (1u << kFaultSiteCount) - 1u);
    for (std::size_t k = 0; k < kFaultSiteCount; ++k) hits[k] += r.fault_point_hits[k];
  }
  EXPECT_GT(hits[static_cast<std::size_t>(FaultSite::timer_early)], 10u);
  EXPECT_GT(hits[static_cast<std::size_t>(FaultSite::ack_swallowed)], 10u);
}

TEST(ChaosFuzzerFaultPoints, ShareSwitchesSitesPerRunAndRunsAreDeterministic) {
  int on = 0, runs = 0;
  for (std::uint64_t s = 1; s <= 40; ++s) {
    RunOptions o = hostile(4, s);
    o.fault_points.share = 0.5;
    const RunResult a = Engine<>(o).run();
    const RunResult b = Engine<>(o).run();
    EXPECT_EQ(steps_text(o.team, a.trace), steps_text(o.team, b.trace));
    EXPECT_EQ(a.fault_point_hits, b.fault_point_hits);
    on += __builtin_popcount(a.fault_sites_on);
    runs += kFaultSiteCount;
  }
  EXPECT_GT(on, runs / 4);      // about half the sites of each run are on
  EXPECT_LT(on, 3 * runs / 4);
  RunOptions off = hostile(4, 1);
  const RunResult r = Engine<>(off).run();
  EXPECT_EQ(r.fault_sites_on, 0u);
  EXPECT_EQ(r.fault_point_hits[0] + r.fault_point_hits[1], 0u);
}

#ifdef ROLESWAP_HAVE_MUTANTS
TEST(ChaosFuzzerFaultPoints, SwallowedAcksAloneCatchSkipRollbackWithAReplayThatReproduces) {
  // No network fault at all: only the core's fault points. Swallowed acknowledgements make SWAP
  // phases fail, released robots are told ABORT, and the mutant's robot skips its roll-back (S2
  // without repair). The replay answers the sites from the recorded bits.
  using M = mutants::SkipRollback;
  RunOptions o = lossy(Variant::hardened, 3, 1, 0);
  o.duration_us = 1'000'000;
  o.initiate_mean_us = 5'000;
  o.team.timing.max_resends = 1;
  o.team.timing.lock_retries = 0;
  o.team.timing.auto_repair = false;
  o.fault_points.share = 1.0;
  std::uint64_t seed = 0;
  const RunResult r = first_violation<M>(o, 10, &seed);
  ASSERT_FALSE(r.ok()) << "not caught in 10 runs";
  EXPECT_EQ(r.violation, Violation::S2);
  const std::vector<Step> shrunk = shrink<M>(o.team, seed, r.trace, r.violation);
  bool swallowed = false;
  for (const Step& st : shrunk) swallowed = swallowed || (st.fault_hits >> 16) != 0;
  EXPECT_TRUE(swallowed) << steps_text(o.team, shrunk);
  EXPECT_LE(shrunk.size(), 40u) << steps_text(o.team, shrunk);
  const ReplayFile f = parse_replay(replay_json(o.team, seed, r.violation, shrunk, o.faults, r.trace.size()));
  EXPECT_EQ(Engine<M>::replay(f.team, f.seed, f.steps).violation, Violation::S2);
  // Without the recorded bits the same steps break nothing: the sites made the difference.
  std::vector<Step> plain = f.steps;
  for (Step& st : plain) st.fault_hits = 0;
  EXPECT_EQ(Engine<M>::replay(f.team, f.seed, plain).violation, Violation::none);
  // And the real core stays safe under the same runs.
  std::uint64_t unused = 0;
  EXPECT_TRUE(first_violation<Node>(o, static_cast<int>(seed - o.seed) + 1, &unused).ok());
}
#endif

TEST(ChaosFuzzer, ReplayFileRejectsGarbage) {
  EXPECT_THROW(parse_replay(nlohmann::json::parse(R"({"format":"other"})")), std::invalid_argument);
  EXPECT_THROW(parse_replay(nlohmann::json::parse(
                   R"({"format":"roleswap-replay/1","config":{"variant":"hardened","robots":40},"steps":[]})")),
               std::invalid_argument);
  EXPECT_THROW(parse_replay(nlohmann::json::parse(
                   R"({"format":"roleswap-replay/1","config":{"variant":"hardened","robots":4},"steps":[{"kind":"fly"}]})")),
               std::invalid_argument);
}

// Each of the explorer's mutants (tests/model/mutants.hpp) under the swarm setting that targets the
// rule it breaks, from seed 1, within a small fixed number of one-second runs. The run counts are the
// measured first catch plus a margin (pinned: a change to the core or the engine may move them).
// Each setting also has its roleswap-fuzz command line (checked by TargetedSettingsReproduceFromTheCommandLine).
struct Targeted {
  RunOptions opt;
  int runs;
  std::string cli;  ///< roleswap-fuzz flags that make the same runs (with --runs, --seed 1, --variant hardened)
};
RunOptions targeted(std::uint8_t robots) {
  RunOptions o = lossy(Variant::hardened, robots, 1, 0);
  o.duration_us = 1'000'000;
  o.initiate_mean_us = 2'000;  // concurrent initiators, all the time
  return o;
}
Targeted ignore_sequence_numbers_setting() {
  RunOptions o = hostile(4, 1);
  o.faults.partition_per_s = 0;
  o.initiate_mean_us = 5'000;
  return {o, 5, "--robots 4 --loss 0.3 --dup 0.1 --reorder --jitter-ms 3 --crash 0.2 --clock-skew 100 --initiate-ms 5"};
}
Targeted accept_second_lock_setting() {
  // Messages overtake each other (jitter of a few round trips), so that a second initiator's LOCK
  // reaches a robot between the first attempt's SWAP and COMMIT; without repair the robot that
  // switched attempts stays role-less (S2). The explorer could not finish this one (3 robots x 2
  // initiators).
  RunOptions o = targeted(3);
  o.team.timing.auto_repair = false;
  o.faults.reorder = true;
  o.faults.jitter_us = 3'000;
  return {o, 30, "--robots 3 --run-seconds 1 --initiate-ms 2 --no-repair --reorder --jitter-ms 3"};
}
Targeted revert_on_timer_after_release_setting() {
  // One-way partitions (a robot hears nobody) of about a lock timeout: a released robot misses the
  // COMMIT and every resend, its timer fires, it takes its old role back while another took it.
  RunOptions o = targeted(3);
  o.initiate_mean_us = 5'000;
  o.faults.partition_per_s = 5;
  o.faults.partition_mean_us = 1'000'000;
  o.faults.partition_shapes = 1u << static_cast<unsigned>(PartitionShape::one_way);
  return {o, 5, "--robots 3 --run-seconds 1 --initiate-ms 5 --partition 5 --partition-ms 1000 --partition-shapes one-way"};
}
Targeted skip_rollback_setting() {
  // Loss with one resend and no retries makes SWAP phases fail often, so that released robots are
  // told ABORT; without repair the one that skipped its roll-back stays role-less (S2).
  RunOptions o = targeted(3);
  o.initiate_mean_us = 5'000;
  o.faults.loss = 0.3;
  o.team.timing.max_resends = 1;
  o.team.timing.lock_retries = 0;
  o.team.timing.auto_repair = false;
  return {o, 15, "--robots 3 --run-seconds 1 --initiate-ms 5 --loss 0.3 --resends 1 --retries 0 --no-repair"};
}
Targeted reuse_attempt_after_restart_setting() {
  // Frequent short crashes of a lone initiator, and late duplicates: an old acknowledgement replayed
  // after the restart renumbers the forgetful robot onto an attempt its teammate still holds (S1).
  RunOptions o = targeted(2);
  o.initiate_mean_us = 1'000;
  o.initiators = 1;
  o.faults.crash_per_s = 20;
  o.faults.crash_mean_downtime_us = 1'000;
  o.faults.dup = 0.5;
  o.faults.dup_max_lag_us = 20'000;
  return {o, 30,
          "--robots 2 --run-seconds 1 --initiate-ms 1 --initiators 0 --crash 20 --crash-downtime-ms 1 --dup 0.5 --dup-lag-ms 20"};
}

#ifdef ROLESWAP_HAVE_MUTANTS
TEST(ChaosFuzzerMutants, IgnoreSequenceNumbers) {
  const Targeted t = ignore_sequence_numbers_setting();
  expect_caught_with_reproducing_replay<mutants::IgnoreSequenceNumbers>(t.opt, t.runs, Violation::S3);
}
TEST(ChaosFuzzerMutants, AcceptSecondLock) {
  const Targeted t = accept_second_lock_setting();
  expect_caught_with_reproducing_replay<mutants::AcceptSecondLock>(t.opt, t.runs, Violation::S2);
}
TEST(ChaosFuzzerMutants, RevertOnTimerAfterRelease) {
  const Targeted t = revert_on_timer_after_release_setting();
  expect_caught_with_reproducing_replay<mutants::RevertOnTimerAfterRelease>(t.opt, t.runs, Violation::S1);
}
TEST(ChaosFuzzerMutants, SkipRollback) {
  const Targeted t = skip_rollback_setting();
  expect_caught_with_reproducing_replay<mutants::SkipRollback>(t.opt, t.runs, Violation::S2);
}
TEST(ChaosFuzzerMutants, ReuseAttemptAfterRestart) {
  const Targeted t = reuse_attempt_after_restart_setting();
  expect_caught_with_reproducing_replay<mutants::ReuseAttemptAfterRestart>(t.opt, t.runs, Violation::S1);
}
#endif

#ifdef ROLESWAP_FUZZ_CLI
TEST(ChaosFuzzerCli, TargetedSettingsReproduceFromTheCommandLine) {
  // The real core under each mutant test's setting, once through the engine and once through
  // roleswap-fuzz with the setting's flags: the same runs (steps, messages, swaps).
  for (const Targeted& t : {ignore_sequence_numbers_setting(), accept_second_lock_setting(),
                            revert_on_timer_after_release_setting(), skip_rollback_setting(),
                            reuse_attempt_after_restart_setting()}) {
    std::uint64_t steps = 0, messages = 0, committed = 0;
    for (int i = 0; i < t.runs; ++i) {
      RunOptions o = t.opt;
      o.seed = o.faults.seed = 1 + static_cast<std::uint64_t>(i);
      o.record = false;
      const RunResult r = Engine<>(o).run();
      ASSERT_TRUE(r.ok()) << t.cli << ": " << r.detail;
      steps += r.steps;
      messages += r.messages;
      committed += r.swaps.committed;
    }
    const std::string cmd = std::string(ROLESWAP_FUZZ_CLI) + " --variant hardened --seed 1 --runs " +
                            std::to_string(t.runs) + " " + t.cli + " --json -";
    FILE* p = popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string out;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    EXPECT_EQ(pclose(p), 0) << cmd;
    const nlohmann::json j = nlohmann::json::parse(out);
    EXPECT_EQ(j.at("steps").get<std::uint64_t>(), steps) << cmd;
    EXPECT_EQ(j.at("messages").get<std::uint64_t>(), messages) << cmd;
    EXPECT_EQ(j.at("swaps").at("committed").get<std::uint64_t>(), committed) << cmd;
    std::printf("%s: %llu steps, %llu committed\n", t.cli.c_str(), static_cast<unsigned long long>(steps),
                static_cast<unsigned long long>(committed));
  }
}
#endif

}  // namespace
}  // namespace roleswap::fuzz
