// Tests of the explorer: pinned state counts, verdicts on the real core, mutants caught with the
// expected property and a shortest trace, traces that replay, and agreement between search modes.
#include <gtest/gtest.h>

#include <cstdio>
#include <deque>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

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

// Two searches that must agree: the same verdict and the same witness (shortest trace) per property.
void expect_same_outcomes(const SearchResult& a, const SearchResult& b, const std::string& what) {
  for (const PropertyOutcome& o : a.properties) {
    const PropertyOutcome* other = b.find(o.property);
    ASSERT_TRUE(other) << what << " " << to_string(o.property);
    EXPECT_EQ(o.verdict, other->verdict) << what << " " << to_string(o.property);
    EXPECT_EQ(o.witness.has_value(), other->witness.has_value()) << what << " " << to_string(o.property);
    if (o.witness && other->witness) {
      EXPECT_EQ(o.witness->steps, other->witness->steps) << what << " " << to_string(o.property);
    }
  }
}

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

// Breadth-first layers and the bounded check: a run cut short at depth d (by --max-depth, or by the
// state bound in the middle of a layer) must have found every state within d steps, exactly the
// states the complete run has there, and must never say "holds".
TEST(ModelCore, IncompleteBreadthFirstRunsAreBoundedChecks) {
  ClusterSpec s = small(Variant::hardened, 3);
  s.bounds.drops = 1;
  const auto full = check(s);
  ASSERT_TRUE(full.complete);
  std::uint64_t sum = 0;
  for (std::uint64_t n : full.layers) sum += n;
  EXPECT_EQ(sum, full.states);
  EXPECT_EQ(full.layers.size(), full.depth + 1);
  EXPECT_EQ(full.checked_depth, static_cast<std::int64_t>(full.depth));
  for (std::size_t workers : {1, 2}) {
    for (std::uint32_t bound : {1u, 6u, 11u}) {
      SearchOptions opt;
      opt.max_depth = bound;
      opt.workers = workers;
      const auto r = check(s, opt);
      const std::string what = "max_depth " + std::to_string(bound) + " workers " + std::to_string(workers);
      EXPECT_FALSE(r.complete) << what;
      EXPECT_EQ(r.verdict, Verdict::incomplete) << what;
      EXPECT_EQ(r.checked_depth, bound) << what;
      ASSERT_EQ(r.layers.size(), bound + 1) << what;
      std::uint64_t within = 0;
      for (std::uint32_t d = 0; d <= bound; ++d) {
        EXPECT_EQ(r.layers[d], full.layers[d]) << what << " depth " << d;
        within += full.layers[d];
      }
      EXPECT_EQ(r.states, within) << what;
      EXPECT_EQ(verdict_of(r, Property::S1), Verdict::incomplete) << what;
      EXPECT_NE(r.find(Property::S1)->note.find("up to " + std::to_string(bound) + " steps"), std::string::npos) << what;
    }
    for (std::uint64_t cap : {500u, 7'000u, 40'000u}) {
      SearchOptions opt;
      opt.max_states = cap;
      opt.workers = workers;
      const auto r = check(s, opt);
      ASSERT_FALSE(r.complete);
      ASSERT_GE(r.checked_depth, 0);
      const auto k = static_cast<std::size_t>(r.checked_depth);
      ASSERT_LT(k, r.layers.size());
      for (std::size_t d = 0; d <= k; ++d) EXPECT_EQ(r.layers[d], full.layers[d]) << "max_states " << cap << " depth " << d;
      // ... and it claims no more: the next layer is not complete yet.
      if (k + 1 < r.layers.size()) {
        EXPECT_LT(r.layers[k + 1], full.layers[k + 1]) << "max_states " << cap;
      }
    }
  }
  SearchOptions deep;
  deep.max_depth = static_cast<std::uint32_t>(full.depth + 1);  // deeper than the space: complete
  const auto r = check(s, deep);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.verdict, full.verdict);
  EXPECT_EQ(r.states, full.states);
  // A depth-first search has no layers to speak of.
  SearchOptions dfs;
  dfs.search = SearchKind::dfs;
  EXPECT_EQ(check(s, dfs).checked_depth, -1);
}

TEST(ModelCore, DepthBoundFindsViolationsWithinItOnly) {
  // The paper's resend variant breaks S1 in five steps: a bound of five finds it (with the same
  // shortest trace, also in compaction mode, whose second search runs under the same bound); four does
  // not, and says "incomplete", not "holds".
  const auto s = small(Variant::paper_resend, 3);
  for (bool compact : {false, true}) {
    SearchOptions opt;
    opt.compact = compact;
    opt.liveness = false;
    opt.max_depth = 5;
    const auto r = check(s, opt);
    ASSERT_EQ(verdict_of(r, Property::S1), Verdict::violated);
    EXPECT_EQ(r.find(Property::S1)->witness->steps.size(), 5u);
    expect_replays<Node>(s, r, Property::S1);
    opt.max_depth = 4;
    const auto shallow = check(s, opt);
    EXPECT_EQ(verdict_of(shallow, Property::S1), Verdict::incomplete);
    EXPECT_EQ(shallow.verdict, Verdict::incomplete);
  }
}

// The frontier's spill file keeps FIFO order and every byte, however pushes and pops interleave
// (breadth-first search pushes a layer while it pops the previous one, and catches up at the end).
TEST(ModelFrontier, SpilledRecordsComeBackInOrder) {
  detail::RecordQueue q(1 << 16);
  ASSERT_EQ(q.spill_to(::testing::TempDir(), 3 << 16), "");
  SplitMix64 rng(7);
  std::deque<std::pair<std::uint32_t, std::uint32_t>> expected;  // (serial, total length)
  std::uint32_t next = 0;
  std::size_t most_in_memory = 0;
  auto push = [&] {
    const auto total = static_cast<std::uint32_t>(8 + rng.next() % 600);
    std::uint8_t* p = q.push(total);
    std::memcpy(p, &total, 4);
    for (std::uint32_t i = 4; i < total; ++i) p[i] = static_cast<std::uint8_t>(next * 31 + i);
    expected.push_back({next++, total});
  };
  auto pop = [&] {
    const std::uint8_t* p = q.pop();
    const auto [serial, total] = expected.front();
    expected.pop_front();
    std::uint32_t head;
    std::memcpy(&head, p, 4);
    ASSERT_EQ(head, total) << "record " << serial;
    for (std::uint32_t i = 4; i < total; ++i) ASSERT_EQ(p[i], static_cast<std::uint8_t>(serial * 31 + i)) << serial;
  };
  for (int round = 0; round < 40; ++round) {
    const std::uint64_t pushes = rng.next() % 3000, pops = rng.next() % 3000;
    for (std::uint64_t i = 0; i < pushes; ++i) push();
    for (std::uint64_t i = 0; i < pops && !expected.empty(); ++i) pop();
    most_in_memory = std::max(most_in_memory, q.memory_bytes());
    ASSERT_EQ(q.size(), expected.size());
  }
  while (!expected.empty()) pop();
  EXPECT_TRUE(q.empty());
  EXPECT_GT(q.peak_spilled_bytes(), std::size_t{1} << 20);  // it did spill, a lot
  EXPECT_EQ(q.spilled_bytes(), 0u);
  EXPECT_LE(most_in_memory, std::size_t{5} << 16);  // the budget, plus the chunk being filled and a spare
  EXPECT_EQ(q.spill_error(), "");
}

TEST(ModelFrontier, SpillingChangesNothingButMemory) {
  ClusterSpec s = small(Variant::hardened, 3);
  s.bounds.dups = 1;
  SearchOptions plain;
  plain.liveness = false;
  const auto a = check(s, plain);
  for (std::size_t workers : {1, 2}) {
    SearchOptions spill = plain;
    spill.spill_dir = ::testing::TempDir();
    spill.frontier_chunk_bytes = 1 << 16;
    spill.frontier_memory_bytes = 1 << 18;
    spill.workers = workers;
    const auto b = check(s, spill);
    EXPECT_GT(b.peak_spilled_bytes, std::size_t{4} << 20);
    EXPECT_LE(b.peak_frontier, std::size_t{6} << 16);
    EXPECT_EQ(a.states, b.states);
    EXPECT_EQ(a.transitions, b.transitions);
    EXPECT_EQ(a.layers, b.layers);
    EXPECT_EQ(a.depth, b.depth);
    EXPECT_EQ(a.verdict, b.verdict);
    expect_same_outcomes(a, b, "spilled, workers " + std::to_string(workers));
  }
  // A violation's shortest trace, rebuilt in compaction mode, is the same with a spilled frontier.
  ClusterSpec paper = small(Variant::paper_rollback, 3);
  paper.bounds.drops = 1;
  SearchOptions compact;
  compact.compact = true;
  const auto c = check(paper, compact);
  ASSERT_EQ(verdict_of(c, Property::S1), Verdict::violated);
  compact.spill_dir = ::testing::TempDir();
  compact.frontier_chunk_bytes = 1 << 12;
  compact.frontier_memory_bytes = 1 << 13;
  const auto d = check(paper, compact);
  EXPECT_GT(d.peak_spilled_bytes, 0u);
  EXPECT_EQ(c.states, d.states);
  expect_same_outcomes(c, d, "paper-rollback, compaction, spilled");
  // A directory that cannot take the file is an error, not a crash or a silent in-memory run.
  SearchOptions nowhere = plain;
  nowhere.spill_dir = "/nonexistent/roleswap";
  EXPECT_THROW(check(s, nowhere), std::runtime_error);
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
  EXPECT_EQ(a.transitions, d.transitions);
  EXPECT_EQ(a.states, e.states);
  // Depth-first keeps only its path (about 20 states deep here, each with its record and decoded
  // state), breadth-first a whole level.
  EXPECT_LT(d.peak_frontier, 512u * 1024u);
  EXPECT_GE(a.peak_frontier, 1u << 20);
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

TEST(ModelModes, FastPathMatchesReferenceOnEveryTransition) {
  // --check-determinism re-executes every step twice: once more on the explorer's fast path (records
  // built from the parent's) and once on the reference path (apply + encode); all three must agree.
  struct Case {
    Variant v;
    std::uint8_t drops, dups, crashes, partitions;
    TimingModel timing;
    bool fifo = false;
    bool collect_inert = false;
  };
  for (const Case& k : {Case{Variant::hardened, 1, 0, 0, 0, TimingModel::async}, Case{Variant::hardened, 0, 1, 0, 0, TimingModel::async},
                        Case{Variant::hardened, 1, 1, 0, 0, TimingModel::async, false, true},
                        Case{Variant::hardened, 0, 0, 1, 0, TimingModel::async, false, true},
                        Case{Variant::hardened, 0, 0, 1, 0, TimingModel::async}, Case{Variant::paper_rollback, 1, 1, 0, 1, TimingModel::async},
                        Case{Variant::paper_resend, 0, 1, 1, 0, TimingModel::bounded},
                        Case{Variant::hardened, 0, 0, 0, 0, TimingModel::ordered_timers},
                        Case{Variant::hardened, 1, 1, 0, 0, TimingModel::async, true},
                        Case{Variant::paper_rollback, 0, 1, 1, 1, TimingModel::async, true}}) {
    ClusterSpec s = small(k.v, k.v == Variant::hardened && k.crashes ? 2 : 3);
    s.bounds.drops = k.drops;
    s.bounds.dups = k.dups;
    s.bounds.crashes = k.crashes;
    s.bounds.partitions = k.partitions;
    s.bounds.timing = k.timing;
    s.bounds.fifo = k.fifo;
    s.collect_inert = k.collect_inert;
    SearchOptions det;
    det.check_determinism = true;
    det.liveness = false;
    det.max_states = 60'000;
    SearchOptions plain = det;
    plain.check_determinism = false;
    const auto a = check(s, det), b = check(s, plain);
    EXPECT_EQ(verdict_of(a, Property::determinism) == Verdict::violated, false) << to_string(k.v);
    EXPECT_EQ(a.states, b.states) << to_string(k.v);
    EXPECT_EQ(a.transitions, b.transitions) << to_string(k.v);
  }
}

// The explorer opens every state it expands in one pass (Cluster::expand_record: decode, component
// hashes and what cached steps need of the parent, through caches of decoded records). It must give
// what decode(), hash_record() and parent_values() give separately, on every reachable state, with
// the caches warm (they persist across states, as in the search).
TEST(ModelModes, OnePassOpeningMatchesDecodeHashAndValues) {
  struct Case {
    std::uint8_t robots;
    std::uint8_t drops, dups, crashes;
    bool fifo;
  };
  for (const Case& k : {Case{3, 1, 0, 0, false}, Case{3, 0, 0, 0, true}, Case{2, 1, 1, 1, false}, Case{2, 0, 1, 1, true}}) {
    ClusterSpec s = small(Variant::hardened, k.robots);
    s.bounds.drops = k.drops;
    s.bounds.dups = k.dups;
    s.bounds.crashes = k.crashes;
    s.bounds.fifo = k.fifo;
    s.team.timing.max_repairs = 1;
    const std::string what = "robots " + std::to_string(k.robots) + " drops " + std::to_string(k.drops) + " dups " +
                             std::to_string(k.dups) + " crashes " + std::to_string(k.crashes) + (k.fifo ? " fifo" : "");
    using C = Cluster<Node>;
    const C c(s);
    std::vector<std::uint8_t> buf(c.max_encoded_size() + 16);
    auto encoding = [&](const World& w) {
      return std::string(reinterpret_cast<const char*>(buf.data()), c.encode(w, buf.data()));
    };
    std::unordered_set<std::string> seen{encoding(c.initial())};
    std::deque<std::string> todo{*seen.begin()};
    auto cache = std::make_unique<C::DecodeCache>();
    auto h1 = std::make_unique<C::RecordHashes>(), h2 = std::make_unique<C::RecordHashes>();
    auto v1 = std::make_unique<C::ParentValues>(), v2 = std::make_unique<C::ParentValues>();
    World w1, w2;
    std::size_t states = 0, messages = 0, failures = 0;
    while (!todo.empty() && failures < 3 && states < 30000) {  // (the first 30,000 of each, breadth-first)
      const std::string rec = todo.front();
      todo.pop_front();
      const auto* in = reinterpret_cast<const std::uint8_t*>(rec.data());
      c.decode(in, w1);
      c.hash_record(in, *h1);
      c.parent_values(w1, *v1);
      c.expand_record(in, w2, *cache, *h2, v2.get());
      ++states;
      messages += w1.nmsg;
      bool same = encoding(w1) == encoding(w2) && w1.timer_rank == w2.timer_rank && w1.durable == w2.durable &&
                  w1.attempts_left == w2.attempts_left && h1->total == h2->total && h1->header == h2->header &&
                  v1->big == v2->big && v1->nodes == v2->nodes && v1->msgs == v2->msgs;
      for (RobotId r = 0; r < k.robots; ++r) {
        same = same && w1.node[r] == w2.node[r] && h1->node[r] == h2->node[r] && v1->nodes_but[r] == v2->nodes_but[r];
        if (w1.crashes_left > 0) same = same && h1->durable[r] == h2->durable[r];
        for (RobotId t = 0; t < k.robots; ++t) same = same && v1->load[r * k.robots + t] == v2->load[r * k.robots + t];
      }
      for (std::size_t j = 0; j < w1.nmsg; ++j) {
        same = same && w1.net[j].msg == w2.net[j].msg && w1.net[j].count == w2.net[j].count && h1->msg[j] == h2->msg[j] &&
               h1->msg_base[j] == h2->msg_base[j] && h1->link[j] == h2->link[j] && h1->key[j][0] == h2->key[j][0] &&
               h1->key[j][1] == h2->key[j][1] && v1->msg[j] == v2->msg[j] && v1->msgs_but[j] == v2->msgs_but[j];
        if (k.fifo) same = same && h1->pos[j] == h2->pos[j];
      }
      same = same && h1->total == c.fingerprint(in);
      if (!same) {
        ADD_FAILURE() << what << ": the one-pass opening differs on state " << states;
        ++failures;
      }
      c.for_each_action(w1, [&](const Action& a) {
        World n;
        n.assign(w1);
        StepEffects eff;
        if (c.apply(n, a, eff) != StepStatus::ok) return;
        std::string e = encoding(n);
        if (seen.insert(e).second) todo.push_back(std::move(e));
      });
    }
    EXPECT_GT(states, 1000u) << what;
    EXPECT_GT(messages, states) << what;
  }
}

TEST(ModelModes, StepCacheAgreesWithFullPath) {
  // The cache of local steps (Cluster::apply_cached) must give the same search as running the node
  // code on every step: same states, transitions, blocked steps, depth, verdicts and shortest traces.
  // Also with inert messages collected, where a cached step leaves out what it made inert.
  struct Case {
    Variant v;
    std::uint8_t drops, dups, crashes, partitions;
    bool fifo, liveness;
    std::uint32_t initiators;
    bool collect_inert = false;
  };
  for (const Case& k : {Case{Variant::hardened, 1, 1, 0, 0, false, true, 1}, Case{Variant::hardened, 0, 0, 1, 0, false, false, 3},
                        Case{Variant::paper_resend, 1, 0, 0, 0, false, true, 3}, Case{Variant::paper_rollback, 0, 1, 0, 1, false, false, 1},
                        Case{Variant::hardened, 1, 0, 0, 0, true, false, 1}, Case{Variant::paper_rollback, 1, 1, 0, 0, true, true, 1},
                        Case{Variant::hardened, 1, 1, 0, 0, false, false, 3, true},
                        Case{Variant::hardened, 0, 1, 1, 0, false, false, 3, true}}) {
    ClusterSpec s = small(k.v, k.v == Variant::hardened && k.crashes ? 2 : 3, k.initiators);
    s.bounds.drops = k.drops;
    s.bounds.dups = k.dups;
    s.bounds.crashes = k.crashes;
    s.bounds.partitions = k.partitions;
    s.bounds.fifo = k.fifo;
    s.bounds.channel_capacity = 2;  // some steps wait on a full link: the cache must block them too
    s.collect_inert = k.collect_inert;
    SearchOptions cached;
    cached.liveness = k.liveness;
    cached.max_states = 150'000;
    SearchOptions full = cached;
    full.step_cache = false;
    const auto a = check(s, cached), b = check(s, full);
    const std::string what = std::string(to_string(k.v)) + (k.fifo ? " fifo" : "") + (k.collect_inert ? " collect" : "");
    EXPECT_GT(a.cached_steps, a.transitions / 2) << what;
    EXPECT_EQ(b.cached_steps, 0u) << what;
    EXPECT_EQ(a.states, b.states) << what;
    EXPECT_EQ(a.transitions, b.transitions) << what;
    EXPECT_EQ(a.blocked, b.blocked) << what;
    EXPECT_GT(a.blocked, 0u) << what;
    EXPECT_EQ(a.depth, b.depth) << what;
    EXPECT_EQ(a.edges, b.edges) << what;
    expect_same_outcomes(a, b, what);
  }
}

TEST(ModelModes, ParallelSearchIsTheSequentialOne) {
  // Breadth-first search with several workers expands states in parallel but looks them up in
  // frontier order: every count, verdict and trace must be the one-thread search's, also when a
  // bound or the first violation stops it in the middle of a round, in compaction mode (whose traces
  // come from a second search), in exact mode, with the liveness graph and with --check-determinism.
  struct Case {
    Variant v;
    std::uint8_t drops, dups, crashes;
    std::uint32_t initiators;
    bool liveness, compact, exact, determinism, stop_at_first, fifo;
    std::uint64_t max_states;
  };
  for (const Case& k : {Case{Variant::hardened, 1, 1, 0, 1, true, false, false, false, false, false, 0},
                        Case{Variant::hardened, 0, 0, 1, 3, false, true, false, false, false, false, 30'001},
                        Case{Variant::paper_resend, 1, 0, 0, 3, true, false, false, false, false, false, 0},
                        Case{Variant::paper_rollback, 0, 1, 0, 1, false, true, false, false, false, true, 0},
                        Case{Variant::paper_rollback, 1, 0, 0, 3, false, false, false, false, true, false, 0},
                        Case{Variant::hardened, 1, 0, 0, 1, false, false, true, true, false, false, 20'000}}) {
    ClusterSpec s = small(k.v, k.v == Variant::hardened && k.crashes ? 2 : 3, k.initiators);
    s.bounds.drops = k.drops;
    s.bounds.dups = k.dups;
    s.bounds.crashes = k.crashes;
    s.bounds.fifo = k.fifo;
    SearchOptions one;
    one.liveness = k.liveness;
    one.compact = k.compact;
    one.exact = k.exact;
    one.check_determinism = k.determinism;
    one.stop_at_first = k.stop_at_first;
    one.max_states = k.max_states ? k.max_states : 60'000;
    const auto a = check(s, one);
    for (std::size_t workers : {2, 3}) {
      SearchOptions many = one;
      many.workers = workers;
      const auto b = check(s, many);
      const std::string what = std::string(to_string(k.v)) + " workers " + std::to_string(workers);
      EXPECT_EQ(a.complete, b.complete) << what;
      EXPECT_EQ(a.states, b.states) << what;
      EXPECT_EQ(a.transitions, b.transitions) << what;
      EXPECT_EQ(a.cached_steps, b.cached_steps) << what;
      EXPECT_EQ(a.blocked, b.blocked) << what;
      EXPECT_EQ(a.depth, b.depth) << what;
      EXPECT_EQ(a.edges, b.edges) << what;
      EXPECT_EQ(a.trace_rebuild_states, b.trace_rebuild_states) << what;
      EXPECT_EQ(a.collision_probability, b.collision_probability) << what;
      EXPECT_EQ(a.verdict, b.verdict) << what;
      expect_same_outcomes(a, b, what);
    }
  }
}

TEST(ModelModes, CompactionKeepsCountsVerdictsAndTraces) {
  for (Variant v : {Variant::hardened, Variant::paper_resend, Variant::paper_rollback}) {
    ClusterSpec s = small(v, 3);
    s.bounds.drops = 1;
    SearchOptions plain;
    plain.liveness = false;
    SearchOptions compact = plain;
    compact.compact = true;
    const auto a = check(s, plain), b = check(s, compact);
    EXPECT_EQ(a.states, b.states) << to_string(v);
    EXPECT_LE(b.bytes_per_state, 16.0) << to_string(v);
    EXPECT_EQ(b.trace_bytes_per_state, 0.0);
    for (Property p : {Property::S1, Property::S2, Property::S3, Property::deadlock}) {
      ASSERT_EQ(verdict_of(a, p), verdict_of(b, p)) << to_string(v) << " " << to_string(p);
      if (verdict_of(b, p) != Verdict::violated) continue;
      // The rebuilt trace is the same shortest one, and it replays.
      EXPECT_EQ(a.find(p)->witness->steps, b.find(p)->witness->steps) << to_string(v) << " " << to_string(p);
      if (p != Property::deadlock) expect_replays<Node>(s, b, p);
    }
  }
}

TEST(ModelModes, StopAtFirstGivesTheShortestTrace) {
  const auto s = small(Variant::paper_rollback, 3);
  SearchOptions opt;
  opt.stop_at_first = true;
  const auto full = check(s), first = check(s, opt);
  EXPECT_EQ(first.verdict, Verdict::violated);
  EXPECT_FALSE(first.complete);
  EXPECT_LT(first.states, full.states);
  ASSERT_EQ(verdict_of(first, Property::S1), Verdict::violated);
  EXPECT_EQ(first.find(Property::S1)->witness->steps.size(), full.find(Property::S1)->witness->steps.size());
  EXPECT_EQ(verdict_of(first, Property::L1), Verdict::incomplete);  // never "holds" on a cut-short search
  expect_replays<Node>(s, first, Property::S1);
}

// ---- inert messages (ClusterSpec::collect_inert, roleswap-check --collect-inert) ----

// What makes collecting inert messages sound is Node::ignores_forever: a message it names must be
// refused with nothing changed, and stay named in every successor while it is in flight. Both are
// checked on every reachable state of small unreduced spaces, over every action (crashes included).
TEST(ModelInert, IgnoredMessagesStayIgnoredOnEveryReachableState) {
  struct Case {
    std::uint8_t robots;
    std::uint32_t initiators;
    std::uint8_t retries, drops, dups, crashes, repairs;
    bool fifo;
    TimingModel timing = TimingModel::async;
  };
  // (Unreduced sizes: 125,331, 44,901, 99,056 states; the others are smaller.)
  for (const Case& k : {Case{3, 1, 0, 1, 0, 0, 0, false}, Case{2, 3, 0, 0, 0, 0, 0, false},
                        Case{2, 1, 0, 0, 0, 1, 1, false}, Case{2, 3, 0, 0, 1, 0, 0, false},
                        Case{2, 3, 0, 1, 0, 0, 0, true}, Case{2, 3, 0, 1, 0, 0, 0, false, TimingModel::ordered_timers},
                        Case{2, 1, 0, 0, 1, 1, 1, false, TimingModel::bounded}}) {
    ClusterSpec s = small(Variant::hardened, k.robots, k.initiators);
    s.team.timing.lock_retries = k.retries;
    s.team.timing.max_repairs = k.repairs;
    s.team.timing.auto_repair = k.crashes == 0 || k.repairs > 0;
    s.bounds.drops = k.drops;
    s.bounds.dups = k.dups;
    s.bounds.crashes = k.crashes;
    s.bounds.fifo = k.fifo;
    s.bounds.timing = k.timing;
    const std::string what = "robots " + std::to_string(k.robots) + " drops " + std::to_string(k.drops) + " dups " +
                             std::to_string(k.dups) + " crashes " + std::to_string(k.crashes) + (k.fifo ? " fifo " : " ") +
                             to_string(k.timing);
    const Cluster<Node> c(s);
    const TeamConfig& cfg = c.team();
    std::vector<std::uint8_t> buf(c.max_encoded_size());
    auto encoding = [&](const World& w) {
      return std::string(reinterpret_cast<const char*>(buf.data()), c.encode(w, buf.data()));
    };
    std::unordered_set<std::string> seen{encoding(c.initial())};
    std::deque<std::string> todo{*seen.begin()};
    std::size_t named = 0, failures = 0;
    World w;
    while (!todo.empty() && failures < 5) {
      c.decode(reinterpret_cast<const std::uint8_t*>(todo.front().data()), w);
      todo.pop_front();
      std::vector<Message> inert;
      for (std::uint16_t i = 0; i < w.nmsg; ++i) {
        const Message& m = w.net[i].msg;
        if (!Node::ignores_forever(cfg, w.node[m.to], m)) continue;
        inert.push_back(m);
        ++named;
        World d;
        d.assign(w);
        StepEffects eff;
        ASSERT_EQ(c.step(d, Action{ActionKind::deliver, m.to, i}, eff), StepStatus::ok) << what;
        bool refused = d.node[m.to] == w.node[m.to] && d.durable[m.to] == w.durable[m.to] && eff.out.messages.empty() &&
                       !eff.out.persist && !eff.stale_acted && d.timer_rank == w.timer_rank;
        for (const Event& e : eff.out.events) refused = refused && e.kind == EventKind::message_rejected;
        if (!refused) {
          ADD_FAILURE() << what << ": a message named ignored-forever acts: " << to_string(m.type) << " to robot "
                        << int{m.to} << " in phase " << to_string(w.node[m.to].phase);
          ++failures;
        }
      }
      c.for_each_action(w, [&](const Action& a) {
        World n;
        n.assign(w);
        StepEffects eff;
        if (c.step(n, a, eff) != StepStatus::ok) return;
        for (const Message& m : inert) {
          bool waiting = false;
          for (std::size_t j = 0; j < n.nmsg; ++j) waiting = waiting || n.net[j].msg == m;
          if (waiting && !Node::ignores_forever(cfg, n.node[m.to], m)) {
            ADD_FAILURE() << what << ": " << to_string(m.type) << " to robot " << int{m.to} << " is no longer ignored after "
                          << to_string(a.kind) << " by robot " << int{a.robot} << " (phase "
                          << to_string(n.node[m.to].phase) << ")";
            ++failures;
          }
        }
        c.canonicalise(n);
        std::string e = encoding(n);
        if (seen.insert(e).second) todo.push_back(std::move(e));
      });
    }
    EXPECT_GT(named, 0u) << what;  // the check has something to check
  }
}

// The reduced search gives the unreduced one's safety verdicts, in fewer states, and its traces
// (which deliver the collected messages explicitly) replay as runs of the unreduced model.
TEST(ModelModes, CollectInertAgreesWithUnreduced) {
  struct Case {
    std::uint8_t robots;
    std::uint32_t initiators;
    std::uint8_t drops, dups, crashes, repairs;
    bool fifo;
    TimingModel timing = TimingModel::async;
  };
  // (Unreduced: 47,666, 213,401, 567,971, 306,528 (S2 broken: no repair after the crash), 742,846
  // (FIFO: a deadlock on the channel bound), 99,056 and 44,901 states; ordered timers: 120,392 and
  // 1,021 (S2 broken); bounded: 10,206 and 549 (S2 broken).)
  for (const Case& k : {Case{3, 1, 0, 0, 0, 0, false}, Case{3, 1, 2, 0, 0, 0, false}, Case{3, 1, 0, 1, 0, 0, false},
                        Case{3, 1, 0, 0, 1, 0, false}, Case{3, 1, 0, 0, 0, 0, true}, Case{2, 1, 0, 0, 1, 1, false},
                        Case{2, 3, 0, 0, 0, 0, false}, Case{2, 3, 1, 0, 0, 0, false, TimingModel::ordered_timers},
                        Case{2, 1, 0, 0, 1, 0, false, TimingModel::ordered_timers},
                        Case{3, 1, 0, 0, 0, 0, false, TimingModel::bounded},
                        Case{2, 1, 0, 0, 1, 0, false, TimingModel::bounded}}) {
    ClusterSpec s = small(Variant::hardened, k.robots, k.initiators);
    s.team.timing.max_repairs = k.repairs;
    s.team.timing.auto_repair = k.crashes == 0 || k.repairs > 0;  // no repair: S2 breaks after a crash
    s.bounds.drops = k.drops;
    s.bounds.dups = k.dups;
    s.bounds.crashes = k.crashes;
    s.bounds.fifo = k.fifo;
    s.bounds.timing = k.timing;
    ClusterSpec reduced_spec = s;
    reduced_spec.collect_inert = true;
    const std::string what = "robots " + std::to_string(k.robots) + " drops " + std::to_string(k.drops) + " dups " +
                             std::to_string(k.dups) + " crashes " + std::to_string(k.crashes) + (k.fifo ? " fifo " : " ") +
                             to_string(k.timing);
    SearchOptions opt;
    opt.liveness = false;
    const auto plain = check(s, opt), reduced = check(reduced_spec, opt);
    ASSERT_TRUE(plain.complete && reduced.complete) << what;
    EXPECT_LT(reduced.states, plain.states) << what;
    for (Property p : {Property::S1, Property::S2, Property::S3, Property::deadlock, Property::sometimes_commit,
                       Property::sometimes_roles_move})
      EXPECT_EQ(verdict_of(plain, p), verdict_of(reduced, p)) << what << " " << to_string(p);
    for (Property p : {Property::S1, Property::S2, Property::S3})
      if (verdict_of(reduced, p) == Verdict::violated) expect_replays<Node>(reduced_spec, reduced, p);
    if (verdict_of(reduced, Property::deadlock) == Verdict::violated) {
      // A deadlock's last state has a busy robot and no delivery or timer: the collected messages are
      // delivered in the trace, not left in flight.
      const Cluster<Node> c(reduced_spec);
      const auto run = Checker<Node>::replay(c, *reduced.find(Property::deadlock)->witness);
      EXPECT_GE(run.actions.size(), reduced.find(Property::deadlock)->witness->steps.size());
      EXPECT_EQ(c.first_inert(run.worlds.back()), -1) << what;
    }
  }
  // Pinned: the base configuration's reduced count (roleswap-check --robots 3 --initiators 0
  // --attempts 1 --resends 1 --retries 0 --proposals changing --collect-inert: 47,666 without).
  SearchOptions opt;
  opt.liveness = false;
  ClusterSpec base = small(Variant::hardened, 3);
  base.collect_inert = true;
  EXPECT_EQ(check(base, opt).states, 8346u);
  // Liveness is not checked on the reduced graph, and says why.
  const auto live = check(base);
  EXPECT_EQ(verdict_of(live, Property::L1), Verdict::unchecked);
}

TEST(ModelModes, MemoryBoundCoversTheLivenessCheck) {
  // The memory bound counts what the liveness check allocates after the search (per state about 54
  // bytes), so a bound that the search structures alone fit in, but not with the liveness check,
  // ends "incomplete" before the check instead of running past the bound.
  ClusterSpec s = small(Variant::hardened, 3);
  s.bounds.drops = 1;
  SearchOptions free_run;
  free_run.max_memory_bytes = 0;
  const auto full = check(s, free_run);
  ASSERT_TRUE(full.complete);
  ASSERT_GT(full.edges, 0u);
  ASSERT_GT(full.states, 10'000u);
  // The visited set, the frontier's peak, the parent log and the edges, as allocated at the end.
  const auto search_only = static_cast<std::uint64_t>(full.visited_bytes) + full.peak_frontier + 2 * 6 * full.states +
                           2 * sizeof(std::uint32_t) * 4 * full.edges + 2 * 2 * full.states;
  SearchOptions bounded = free_run;
  bounded.max_memory_bytes = search_only + 20 * full.states;  // less than the liveness check's share
  const auto stopped = check(s, bounded);
  EXPECT_FALSE(stopped.complete);
  EXPECT_EQ(stopped.stop_reason, "memory bound reached");
  EXPECT_EQ(verdict_of(stopped, Property::L1), Verdict::incomplete);
  EXPECT_EQ(verdict_of(stopped, Property::L2), Verdict::incomplete);
  SearchOptions roomy = free_run;
  roomy.max_memory_bytes = search_only + 60 * full.states + 16 * full.edges;
  const auto done = check(s, roomy);
  EXPECT_TRUE(done.complete) << done.stop_reason;
  EXPECT_EQ(done.states, full.states);
  EXPECT_EQ(verdict_of(done, Property::L2), verdict_of(full, Property::L2));
}

TEST(ModelModes, CollectInertIsRefusedWhereUnsound) {
  // (Every timing model allows it: deliveries never wait, and an ignored one changes no timer.)
  ClusterSpec s = small(Variant::hardened, 2);
  s.collect_inert = true;
  for (TimingModel t : {TimingModel::async, TimingModel::ordered_timers, TimingModel::bounded}) {
    s.bounds.timing = t;
    EXPECT_EQ(check_spec(s), "") << to_string(t);
  }
  ClusterSpec paper = small(Variant::paper_rollback, 2);
  paper.collect_inert = true;
  EXPECT_NE(check_spec(paper), "");
  // A node type that does not say what it ignores (the test mutants) cannot be reduced.
  ClusterSpec m = small(Variant::hardened, 2);
  m.collect_inert = true;
  EXPECT_THROW(Cluster<mutants::IgnoreSequenceNumbers>{m}, std::invalid_argument);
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
  // running). With three robots and two initiators: robot 2, released by attempt A, takes B's lock
  // (the mutant), B is refused by the busy initiator of A and aborts, so robot 2 goes back to the role
  // it held when B locked it, none; A's COMMIT is then refused as another attempt's and the team goes
  // quiet with a role unheld (S2; without repair, which would hide it). The violation is deep (about
  // 21 steps) and the two-initiator space too big for a breadth-first search in the unit suite, so
  // this test searches depth-first, stops at the first violation, in compaction mode: the trace is a
  // real, replayable one but not a shortest one.
  ClusterSpec s = small(Variant::hardened, 3, /*initiators=*/0b011);
  s.team.timing.auto_repair = false;
  Assignment p;  // one proposal, [0 2 1], for both initiators: robots 1 and 2 each let go of a role
  p[0] = 0;
  p[1] = 2;
  p[2] = 1;
  s.proposals = {p};
  SearchOptions opt;
  opt.stop_at_first = true;
  opt.compact = true;
  opt.liveness = false;
  opt.max_states = 4'000'000;
  opt.search = SearchKind::dfs;
  const auto r = check<mutants::AcceptSecondLock>(s, opt);
  std::string all;
  for (const auto& o : r.properties) all += std::string(to_string(o.property)) + "=" + to_string(o.verdict) + " ";
  ASSERT_EQ(verdict_of(r, Property::S2), Verdict::violated) << all;
  // The depth-first search enters each state's first new successor (a path stack): its trace is the
  // path it was on when it met the violation.
  EXPECT_EQ(r.find(Property::S2)->witness->steps.size(), 35u);
  expect_replays<mutants::AcceptSecondLock>(s, r, Property::S2);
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

TEST(ModelMutants, KeepLockOnTimerFailsLiveness) {
  // The initiator crashes while robot 1 is locked: the real core's lock timer unlocks it, the mutant's
  // re-arms forever. Safety holds for both; only the fair-cycle check can tell them apart.
  ClusterSpec s = small(Variant::hardened, 2);
  s.bounds.crashes = 1;
  s.team.timing.auto_repair = false;
  const auto real = check<Node>(s);  // (without repair the crash may lose a role, S2: not the point)
  EXPECT_EQ(verdict_of(real, Property::L1), Verdict::holds);
  EXPECT_EQ(verdict_of(real, Property::L2), Verdict::holds);
  const auto r = check<mutants::KeepLockOnTimer>(s);
  EXPECT_EQ(verdict_of(r, Property::S1), Verdict::holds);
  ASSERT_EQ(verdict_of(r, Property::L1), Verdict::violated);
  const Path& lasso = *r.find(Property::L1)->witness;
  EXPECT_LT(lasso.cycle_start, lasso.steps.size()) << "a liveness witness is a lasso";
  const ReplayOutcome back =
      run_replay<mutants::KeepLockOnTimer>(json::parse(replay_json(Cluster<mutants::KeepLockOnTimer>(s),
                                                                    make_trace(Cluster<mutants::KeepLockOnTimer>(s), lasso),
                                                                    Property::L1).dump()));
  EXPECT_TRUE(back.lasso_closed) << back.text;
  EXPECT_TRUE(back.has(Property::L1)) << back.text;
}

TEST(ModelCore, TimePassingOverAnIdleTeamIsNotALivelock) {
  // Under bounded timing an idle team lets time pass forever (a self-loop): the quiet end L2 asks for.
  ClusterSpec s = small(Variant::hardened, 3);
  s.bounds.timing = TimingModel::bounded;
  const auto r = check(s);
  EXPECT_EQ(r.states, 10206u);
  EXPECT_EQ(verdict_of(r, Property::L2), Verdict::holds);
  EXPECT_EQ(r.verdict, Verdict::holds);
  // A robot kept locked forever is still a fair cycle under bounded timing.
  ClusterSpec m = small(Variant::hardened, 2);
  m.bounds.timing = TimingModel::bounded;
  m.bounds.crashes = 1;
  m.team.timing.auto_repair = false;
  EXPECT_EQ(verdict_of(check<mutants::KeepLockOnTimer>(m), Property::L1), Verdict::violated);
}
