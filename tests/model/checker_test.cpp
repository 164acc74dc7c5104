// Tests of the explorer: pinned state counts, verdicts on the real core, mutants caught with the
// expected property and a shortest trace, traces that replay, and agreement between search modes.
#include <gtest/gtest.h>

#include "mutants.hpp"
#include "roleswap/model/report.hpp"

using namespace roleswap;
using namespace roleswap::model;

namespace {

ClusterSpec small(Variant v, std::uint8_t robots, std::uint32_t initiators = 1) {
  ClusterSpec s;
  s.team.variant = v;
  s.team.robots = robots;
  s.team.roles = robots;
  s.team.initial = TeamConfig::identity_assignment(robots);
  s.team.timing.max_resends = 1;
  s.team.timing.lock_retries = 0;
  s.bounds.initiators = initiators;
  s.bounds.attempts = 1;
  for (const Assignment& a : all_assignments(s.team))
    if (a != s.team.initial) s.proposals.push_back(a);
  return s;
}

template <class NodeT = Node>
SearchResult check(const ClusterSpec& spec, SearchOptions opt = {}) {
  const Cluster<NodeT> c(spec);
  return Checker<NodeT>(c, opt).run();
}

Verdict verdict_of(const SearchResult& r, Property p) { return r.find(p)->verdict; }

// Replays a witness and checks that its end shows the property broken.
template <class NodeT>
void expect_replays(const ClusterSpec& spec, const SearchResult& r, Property p) {
  const Cluster<NodeT> c(spec);
  const PropertyOutcome* o = r.find(p);
  ASSERT_TRUE(o && o->witness) << to_string(p);
  const auto run = Checker<NodeT>::replay(c, *o->witness);
  const World& last = run.worlds.back();
  switch (p) {
    case Property::S1: EXPECT_FALSE(exclusive_roles(c.team(), last)); break;
    case Property::S2: EXPECT_FALSE(valid_when_quiet(c, last)); break;
    case Property::S3: ASSERT_FALSE(run.effects.empty()); EXPECT_TRUE(run.effects.back().stale_acted); break;
    default: break;
  }
  // And through the replay file format, as another tool would load it.
  const auto trace = make_trace(c, *o->witness);
  const json file = replay_json(c, trace, p);
  const ReplayOutcome back = run_replay<NodeT>(json::parse(file.dump()));
  EXPECT_TRUE(back.has(p)) << to_string(p) << "\n" << back.text;
}

}  // namespace

// ---- pinned state counts: a change is a regression signal (or a deliberate change of the core) ----

TEST(ModelCounts, HardenedTwoRobots) {
  const auto r = check(small(Variant::hardened, 2));
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.states, 216u);
  EXPECT_EQ(r.verdict, Verdict::holds);
}

TEST(ModelCounts, HardenedThreeRobots) {
  const auto r = check(small(Variant::hardened, 3));
  EXPECT_EQ(r.states, 47666u);
  EXPECT_EQ(r.verdict, Verdict::holds);
}

TEST(ModelCounts, PaperResendTwoRobotsCoreTimings) {
  ClusterSpec s = small(Variant::paper_resend, 2);
  s.team.timing = Timing{};
  s.proposals.clear();  // every valid assignment
  const auto r = check(s);
  EXPECT_EQ(r.states, 13133u);
}

// ---- the real core ---------------------------------------------------------------------------------

TEST(ModelCore, HardenedHoldsUnderLoss) {
  ClusterSpec s = small(Variant::hardened, 3);
  s.bounds.drops = 1;
  const auto r = check(s);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.verdict, Verdict::holds);
  EXPECT_EQ(verdict_of(r, Property::sometimes_commit), Verdict::holds);
  EXPECT_EQ(verdict_of(r, Property::sometimes_roles_move), Verdict::holds);
}

TEST(ModelCore, PaperResendBreaksExclusiveRolesInFiveSteps) {
  const auto s = small(Variant::paper_resend, 3);
  const auto r = check(s);
  EXPECT_EQ(r.verdict, Verdict::violated);
  ASSERT_EQ(verdict_of(r, Property::S1), Verdict::violated);
  EXPECT_EQ(r.find(Property::S1)->witness->steps.size(), 5u);  // initiate, two LOCK/ACKLOCK: the initiator takes its new role first
  expect_replays<Node>(s, r, Property::S1);
}

TEST(ModelCore, PaperRollbackViolationsReplay) {
  ClusterSpec s = small(Variant::paper_rollback, 3);
  s.bounds.drops = 1;
  const auto r = check(s);
  for (Property p : {Property::S1, Property::S2}) {
    std::string all;
  for (const auto& o : r.properties) all += std::string(to_string(o.property)) + "=" + to_string(o.verdict) + " ";
  ASSERT_EQ(verdict_of(r, p), Verdict::violated) << to_string(p) << ": " << all;
    expect_replays<Node>(s, r, p);
  }
}

TEST(ModelCore, DoingNothingFailsNonTriviality) {
  ClusterSpec s = small(Variant::hardened, 3);
  s.bounds.attempts = 0;
  const auto r = check(s);
  EXPECT_EQ(r.states, 1u);
  EXPECT_EQ(verdict_of(r, Property::sometimes_commit), Verdict::violated);
  EXPECT_EQ(r.verdict, Verdict::violated);
}

TEST(ModelCore, StateBoundEndsIncompleteNeverHolds) {
  SearchOptions opt;
  opt.max_states = 1000;
  const auto r = check(small(Variant::hardened, 3), opt);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.verdict, Verdict::incomplete);
  EXPECT_EQ(verdict_of(r, Property::S1), Verdict::incomplete);
}

// ---- search modes agree ---------------------------------------------------------------------------------

TEST(ModelModes, ExactDfsAndFingerprintsAgree) {
  const auto s = small(Variant::hardened, 3);
  SearchOptions exact;
  exact.exact = true;
  SearchOptions dfs;
  dfs.search = SearchKind::dfs;
  SearchOptions det;
  det.check_determinism = true;
  det.liveness = false;
  const auto a = check(s), b = check(s, exact), d = check(s, dfs), e = check(s, det);
  EXPECT_EQ(a.states, b.states);
  EXPECT_EQ(a.states, d.states);
  EXPECT_EQ(a.states, e.states);
  EXPECT_EQ(b.collision_probability, 0.0);
  EXPECT_EQ(verdict_of(e, Property::determinism), Verdict::holds);
}

TEST(ModelModes, SymmetryAgreesWithUnreduced) {
  for (Variant v : {Variant::hardened, Variant::paper_resend, Variant::paper_rollback}) {
    ClusterSpec s = small(v, 3);
    s.bounds.drops = v == Variant::hardened ? 0 : 1;
    s.proposals.clear();  // symmetry needs a permutation-closed proposal set: every assignment
    ClusterSpec sym = s;
    sym.symmetry = true;
    SearchOptions opt;
    opt.liveness = false;
    const auto plain = check(s, opt), reduced = check(sym, opt);
    // From the identity start no two reachable states are role permutations of each other (every
    // role_before still names the start), so the reduction finds nothing to merge here; it must agree.
    EXPECT_LE(reduced.states, plain.states) << to_string(v);
    for (Property p : {Property::S1, Property::S2, Property::S3, Property::deadlock, Property::sometimes_commit})
      EXPECT_EQ(verdict_of(plain, p), verdict_of(reduced, p)) << to_string(v) << " " << to_string(p);
    // Reduced traces are concrete runs too: they replay.
    for (Property p : {Property::S1, Property::S2, Property::S3})
      if (verdict_of(reduced, p) == Verdict::violated) {
        const Cluster<Node> c(sym);
        const auto run = Checker<Node>::replay(c, *reduced.find(p)->witness);
        if (p == Property::S1) {
          EXPECT_FALSE(exclusive_roles(c.team(), run.worlds.back()));
        }
      }
  }
}

TEST(ModelModes, RandomWalksFindPaperViolation) {
  SearchOptions opt;
  opt.search = SearchKind::random;
  opt.walks = 200;
  opt.seed = 7;
  const auto r = check(small(Variant::paper_resend, 3), opt);
  EXPECT_EQ(verdict_of(r, Property::S1), Verdict::violated);
  EXPECT_FALSE(r.complete);
}

// ---- mutants: the checker itself is tested --------------------------------------------------------------

template <class M>
void expect_caught(ClusterSpec s, Property p, std::size_t shortest) {
  const auto real = check<Node>(s);
  EXPECT_EQ(verdict_of(real, p), Verdict::holds) << "the real core must pass this configuration";
  const auto r = check<M>(s);
  std::string all;
  for (const auto& o : r.properties) all += std::string(to_string(o.property)) + "=" + to_string(o.verdict) + " ";
  ASSERT_EQ(verdict_of(r, p), Verdict::violated) << to_string(p) << ": " << all;
  EXPECT_EQ(r.find(p)->witness->steps.size(), shortest);
  expect_replays<M>(s, r, p);
}

TEST(ModelMutants, IgnoreSequenceNumbers) {
  ClusterSpec s = small(Variant::hardened, 2);
  s.bounds.dups = 1;
  expect_caught<mutants::IgnoreSequenceNumbers>(s, Property::S3, 5u);
}

TEST(ModelMutants, AcceptSecondLock) {
  // With two robots the hardened core tolerates this mutant (every decision needs every robot's
  // acknowledgement within one attempt, and a second attempt cannot collect them while the first is
  // running); catching it needs three robots and two initiators, a run too long for the unit suite.
  GTEST_SKIP() << "needs 3 robots x 2 initiators: run roleswap-check on the mutant build (see docs/verification.md)";
}

TEST(ModelMutants, RevertOnTimerAfterRelease) {
  ClusterSpec s = small(Variant::hardened, 3);
  expect_caught<mutants::RevertOnTimerAfterRelease>(s, Property::S1, 10u);
}

TEST(ModelMutants, SkipRollback) {
  ClusterSpec s = small(Variant::hardened, 3);
  s.team.timing.auto_repair = false;
  expect_caught<mutants::SkipRollback>(s, Property::S2, 14u);
}

TEST(ModelMutants, ReuseAttemptAfterRestart) {
  ClusterSpec s = small(Variant::hardened, 2);
  s.bounds.crashes = 1;
  s.bounds.attempts = 2;
  s.team.timing.auto_repair = false;  // without repair a crash loses a role for good (S2); S3 is the point here
  expect_caught<mutants::ReuseAttemptAfterRestart>(s, Property::S1, 9u);
}
