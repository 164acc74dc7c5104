// The chaos fuzzer: catches the paper's variants (and the explorer's mutants) with shrunk replays
// that reproduce, leaves the hardened variant standing under every fault at 11 robots, and is
// deterministic per seed.
#include "roleswap/fuzz/engine.hpp"

#include <gtest/gtest.h>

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
void expect_caught_with_reproducing_replay(const RunOptions& base, int runs) {
  std::uint64_t seed = 0;
  const RunResult r = first_violation<NodeT>(base, runs, &seed);
  ASSERT_FALSE(r.ok()) << "not caught within " << runs << " runs";
  const std::vector<Step> shrunk = shrink<NodeT>(base.team, seed, r.trace, r.violation);
  EXPECT_LE(shrunk.size(), r.trace.size());
  EXPECT_LE(shrunk.size(), 40u) << steps_text(base.team, shrunk);
  const ReplayResult again = Engine<NodeT>::replay(base.team, seed, shrunk);
  EXPECT_EQ(again.violation, r.violation);
  EXPECT_EQ(again.executed.size(), shrunk.size());
  // Through the replay file too.
  const ReplayFile f = parse_replay(replay_json(base.team, seed, r.violation, shrunk, base.faults, r.trace.size()));
  EXPECT_EQ(f.property, r.violation);
  EXPECT_EQ(Engine<NodeT>::replay(f.team, f.seed, f.steps).violation, r.violation);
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

TEST(ChaosFuzzer, ReplayFileRejectsGarbage) {
  EXPECT_THROW(parse_replay(nlohmann::json::parse(R"({"format":"other"})")), std::invalid_argument);
  EXPECT_THROW(parse_replay(nlohmann::json::parse(
                   R"({"format":"roleswap-replay/1","config":{"variant":"hardened","robots":40},"steps":[]})")),
               std::invalid_argument);
  EXPECT_THROW(parse_replay(nlohmann::json::parse(
                   R"({"format":"roleswap-replay/1","config":{"variant":"hardened","robots":4},"steps":[{"kind":"fly"}]})")),
               std::invalid_argument);
}

#ifdef ROLESWAP_HAVE_MUTANTS
RunOptions mutant_options() {
  RunOptions o = hostile(4, 1);
  o.faults.partition_per_s = 0;
  o.initiate_mean_us = 5'000;  // concurrent attempts, often
  return o;
}
TEST(ChaosFuzzerMutants, IgnoreSequenceNumbers) {
  expect_caught_with_reproducing_replay<mutants::IgnoreSequenceNumbers>(mutant_options(), 200);
}
// Not yet caught within 200 runs (reported): AcceptSecondLock, SkipRollback, ReuseAttemptAfterRestart,
// RevertOnTimerAfterRelease. They need schedules the explorer reaches by enumeration (a LOCK of a
// second attempt landing in a narrow window); PCT-style priority scheduling is the next step.
#endif

}  // namespace
}  // namespace roleswap::fuzz
