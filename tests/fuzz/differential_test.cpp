// The fuzzer and the explorer share one definition of a step (model/step.hpp) and of the properties
// (model/properties.hpp); this test makes that a checked fact. Every run the fuzzer records (small
// teams, paper and hardened variants and mutants, loss, duplication, reordering, clock skew,
// partitions, crashes) is re-executed through model::Cluster in async timing, which covers every
// real delay: each recorded step must be an enabled action of the explorer in the state the previous
// steps reached, and after every event the engine executed, the robots' states must be the
// Cluster's (up to what the async abstraction drops: deadline values, where only armed or not
// counts, and the jitter generator, which only feeds deadline values) with the same in-flight count
// and the same S1, S2 and S3 verdicts.
//
// The explorer's own bounds are switched off for the replay, not the runs restricted: every budget
// (attempts, drops, duplicates, crashes) is topped up before each step, the channel capacity is the
// largest the model holds (255 per link, 48 distinct messages), and Bounds::absorb_resends is off
// (a re-send of a message still in flight is a second copy, as on a real network). A run that still
// overflows the model's network would be reported as out of bounds (none does at these sizes).
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "roleswap/fuzz/engine.hpp"
#include "roleswap/fuzz/report.hpp"
#include "roleswap/model/cluster.hpp"
#include "roleswap/model/properties.hpp"
#if __has_include("mutants.hpp")
#include "mutants.hpp"
#define ROLESWAP_HAVE_MUTANTS 1
#endif

namespace roleswap::fuzz {
namespace {

/// What the async abstraction keeps of a robot's state.
NodeState abstracted(NodeState s) {
  if (s.deadline != kNever) s.deadline = 0;
  s.rng = 1;
  return s;
}

std::string state_text(const NodeState& s) {
  return std::string(to_string(s.phase)) + " role " + std::to_string(s.role) + " attempt " + std::to_string(s.attempt.seq) +
         "." + std::to_string(s.attempt.initiator) + "." + std::to_string(s.attempt.incarnation) + " seq " +
         std::to_string(s.seq) + " inc " + std::to_string(s.incarnation) + " acks " + std::to_string(s.acks) + " armed " +
         std::to_string(s.deadline != kNever) + " resends " + std::to_string(s.resends) + " retries " +
         std::to_string(s.retries_left) + " flags " + std::to_string(s.flags);
}

/// A recorded fuzz run re-executed step by step through model::Cluster.
template <class NodeT>
class ClusterReplay {
 public:
  explicit ClusterReplay(const TeamConfig& team) : c_(spec_for(team)), w_(c_.initial()) {}

  /// Applies one recorded step as the explorer's action; an empty string when it was enabled.
  std::string apply(const Step& st) {
    w_.drops_left = w_.dups_left = w_.crashes_left = 255;  // budgets off (see the file comment)
    for (RobotId r = 0; r < w_.robots; ++r) w_.attempts_left[r] = 255;
    std::optional<model::Action> found;
    c_.for_each_action(w_, [&](const model::Action& a) {
      if (found || a.kind != st.kind) return;
      switch (a.kind) {
        case ActionKind::deliver:
        case ActionKind::drop:
        case ActionKind::duplicate:
          if (w_.net[a.arg].msg == st.msg) found = a;
          return;
        case ActionKind::initiate:
          if (a.robot == st.robot && c_.proposals()[a.arg].role_of == st.proposal.role_of) found = a;
          return;
        default:
          if (a.robot == st.robot) found = a;
          return;
      }
    });
    if (!found) return std::string("not an enabled action of the explorer: ") + model::to_string(st.kind) + " robot " +
                       std::to_string(st.robot) + " " + message_text(st.msg, w_.robots);
    if (c_.step(w_, *found, eff_) == model::StepStatus::blocked)
      return "outside the model's network bounds (" + std::to_string(w_.nmsg) + " distinct messages in flight)";
    if (st.kind == ActionKind::deliver) stale_acted_ = eff_.stale_acted;
    kinds_ |= 1u << static_cast<unsigned>(st.kind);
    return {};
  }

  /// Compares the Cluster's world with the engine's checkpoint; an empty string when they agree.
  std::string compare(const std::vector<NodeState>& engine_nodes, const Checkpoint& cp) const {
    for (RobotId r = 0; r < w_.robots; ++r)
      if (!(abstracted(w_.node[r]) == abstracted(engine_nodes[r])))
        return "robot " + std::to_string(r) + ": cluster " + state_text(w_.node[r]) + " | engine " + state_text(engine_nodes[r]);
    if (w_.in_flight() != cp.in_flight)
      return "in flight: cluster " + std::to_string(w_.in_flight()) + ", engine " + std::to_string(cp.in_flight);
    if (model::exclusive_roles(c_.team(), w_) != cp.exclusive) return "S1 verdicts differ";
    if (model::valid_when_quiet(c_, w_) != cp.valid_when_quiet) return "S2 verdicts differ";
    if (stale_acted_ != cp.stale_acted) return "S3 verdicts differ";
    return {};
  }
  void start_event() { stale_acted_ = false; }
  unsigned kinds() const { return kinds_; }

 private:
  static model::ClusterSpec spec_for(const TeamConfig& team) {
    model::ClusterSpec s;
    s.team = team;
    model::Bounds& b = s.bounds;
    b.attempts = b.drops = b.dups = b.crashes = 255;
    b.channel_capacity = 255;
    b.absorb_resends = false;
    b.timing = model::TimingModel::async;
    return s;
  }
  model::Cluster<NodeT> c_;
  model::World w_;
  model::StepEffects eff_{};
  bool stale_acted_ = false;
  unsigned kinds_ = 0;
};

struct Tally {
  std::size_t runs = 0, steps = 0, checkpoints = 0, violations = 0;
  unsigned kinds = 0;
  std::string divergence;  ///< the first disagreement, empty when none
};

std::string prefix(const RunResult& r, std::size_t n) {
  return steps_text(TeamConfig{}, std::vector<Step>(r.trace.begin(), r.trace.begin() + static_cast<long>(n)));
}

/// Runs `runs` seeds from `base` and checks each recorded run against the Cluster (the engine runs
/// EngineNode, the Cluster ClusterNode: the same type but in the test that shows the check has teeth).
template <class EngineNode = Node, class ClusterNode = EngineNode>
Tally check_runs(const RunOptions& base, int runs) {
  Tally t;
  for (int i = 0; i < runs; ++i) {
    RunOptions o = base;
    o.seed = o.faults.seed = base.seed + static_cast<std::uint64_t>(i);
    struct Snapshot {
      Checkpoint cp;
      std::vector<NodeState> node;
    };
    std::vector<Snapshot> snaps;
    o.observer = [&](const Checkpoint& cp) {
      Snapshot s{cp, std::vector<NodeState>(cp.node, cp.node + o.team.robots)};
      s.cp.node = nullptr;
      snaps.push_back(std::move(s));
    };
    const RunResult r = Engine<EngineNode>(o).run();
    ClusterReplay<ClusterNode> replay(o.team);
    std::size_t applied = 0;
    for (const Snapshot& s : snaps) {
      replay.start_event();
      for (; applied < s.cp.trace_length; ++applied) {
        const std::string err = replay.apply(r.trace[applied]);
        if (!err.empty()) {
          t.divergence = "seed " + std::to_string(o.seed) + ", step " + std::to_string(applied + 1) + ": " + err + "\n" + prefix(r, applied + 1);
          return t;
        }
      }
      const std::string diff = replay.compare(s.node, s.cp);
      if (!diff.empty()) {
        t.divergence = "seed " + std::to_string(o.seed) + ", after step " + std::to_string(applied) + ": " + diff + "\n" + prefix(r, applied);
        return t;
      }
      ++t.checkpoints;
    }
    if (applied != r.trace.size()) {
      t.divergence = "seed " + std::to_string(o.seed) + ": steps after the last event";
      return t;
    }
    t.steps += applied;
    t.violations += !r.ok();
    t.kinds |= replay.kinds();
    ++t.runs;
  }
  return t;
}

RunOptions faulty(Variant v, std::uint8_t robots, std::uint64_t seed) {
  RunOptions o;
  o.team.variant = v;
  o.team.robots = o.team.roles = robots;
  o.team.initial = TeamConfig::identity_assignment(robots);
  o.seed = seed;
  o.duration_us = 1'000'000;
  o.initiate_mean_us = 100'000;
  FaultConfig& f = o.faults;
  f.robots = robots;
  f.seed = seed;
  f.loss = 0.3;
  f.dup = 0.1;
  f.reorder = true;
  f.jitter_us = 3'000;
  f.crash_per_s = 0.5;
  f.max_clock_offset_us = 10'000;
  f.max_drift_ppm = 100;
  return o;
}

void print(const char* what, const Tally& t) {
  EXPECT_EQ(t.divergence, "") << what;
  std::printf("%s: %zu runs, %zu steps, %zu checkpoints agreed, %zu violations (same verdicts), step kinds 0x%x\n", what,
              t.runs, t.steps, t.checkpoints, t.violations, t.kinds);
}
constexpr unsigned bit(ActionKind k) { return 1u << static_cast<unsigned>(k); }
constexpr unsigned kEveryFuzzKind = bit(ActionKind::deliver) | bit(ActionKind::drop) | bit(ActionKind::duplicate) |
                                    bit(ActionKind::timer) | bit(ActionKind::initiate) | bit(ActionKind::crash);

TEST(FuzzExplorerDifferential, HardenedFourRobotsUnderEveryFaultArePathsOfTheExplorer) {
  const Tally t = check_runs(faulty(Variant::hardened, 4, 1), 1000);
  print("hardened, 4 robots", t);
  EXPECT_EQ(t.kinds, kEveryFuzzKind);
  EXPECT_GT(t.steps, 100000u);
}

TEST(FuzzExplorerDifferential, HardenedThreeRobotsWithPartitionsAndFrequentCrashes) {
  RunOptions o = faulty(Variant::hardened, 3, 100);
  o.faults.partition_per_s = 2;
  o.faults.crash_per_s = 3;
  o.faults.crash_mean_downtime_us = 20'000;
  const Tally t = check_runs(o, 200);
  print("hardened, 3 robots, partitions", t);
  EXPECT_EQ(t.kinds, kEveryFuzzKind);
}

TEST(FuzzExplorerDifferential, HardenedSixRobotsLongerRuns) {
  RunOptions o = faulty(Variant::hardened, 6, 500);
  o.duration_us = 3'000'000;
  o.faults.partition_per_s = 0.5;
  const Tally t = check_runs(o, 100);
  print("hardened, 6 robots, 3 s", t);
  EXPECT_EQ(t.kinds, kEveryFuzzKind);
}

TEST(FuzzExplorerDifferential, PaperVariantsAgreeUpToAndAtTheirViolations) {
  for (Variant v : {Variant::paper_rollback, Variant::paper_resend}) {
    RunOptions o = faulty(v, 4, 1);
    o.faults.crash_per_s = 0;  // the paper's robots do not survive restarts; loss is what breaks them
    const Tally t = check_runs(o, 100);
    print(to_string(v), t);
    EXPECT_GT(t.violations, 0u) << "the paper's variants break under loss";
  }
}

#ifdef ROLESWAP_HAVE_MUTANTS
TEST(FuzzExplorerDifferential, MutantsAgreeUpToAndAtTheirViolations) {
  RunOptions o = faulty(Variant::hardened, 3, 1);
  o.initiate_mean_us = 5'000;
  o.team.timing.max_resends = 1;
  o.team.timing.lock_retries = 0;
  o.team.timing.auto_repair = false;
  const Tally a = check_runs<mutants::SkipRollback>(o, 20);
  print("SkipRollback", a);
  const Tally b = check_runs<mutants::AcceptSecondLock>(o, 20);
  print("AcceptSecondLock", b);
  const Tally c = check_runs<mutants::IgnoreSequenceNumbers>(o, 20);
  print("IgnoreSequenceNumbers", c);
  EXPECT_GT(a.violations + b.violations + c.violations, 0u);
}

TEST(FuzzExplorerDifferential, ADifferentStepDefinitionIsCaught) {
  // The check has teeth: the engine runs a mutant's step code, the Cluster the real core's.
  RunOptions o = faulty(Variant::hardened, 3, 1);
  o.initiate_mean_us = 5'000;
  const Tally t = check_runs<mutants::IgnoreSequenceNumbers, Node>(o, 20);
  EXPECT_NE(t.divergence, "");
  std::printf("first divergence: %s\n", t.divergence.substr(0, t.divergence.find('\n')).c_str());
}
#endif

}  // namespace
}  // namespace roleswap::fuzz
