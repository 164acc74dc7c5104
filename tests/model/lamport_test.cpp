// The explorer's Lamport renaming against concrete numbers (lamport_check.hpp), and the wide steps:
// a step that starts an attempt just below a renamed gap of two is explored twice (Cluster::step).
#include <gtest/gtest.h>

#include <absl/container/flat_hash_map.h>

#include <algorithm>

#include "lamport_check.hpp"
#include "roleswap/model/report.hpp"

using namespace roleswap;
using namespace roleswap::model;
using lamport_check::Config;

namespace {

Config hardened2(int retries) {
  Config c;
  c.robots = 2;
  c.initiators = 1;
  c.retries = retries;
  return c;
}

// The paper's counters: two initiators, one attempt and one retry each, nothing resent.
Config paper2() {
  Config c;
  c.variant = Variant::paper_resend;
  c.robots = 2;
  c.initiators = 3;
  c.retries = 1;
  c.resends = 0;
  return c;
}

// Soundness: every concrete state's renaming is a state of the renamed explorer (missing == 0).
// Exactness: nothing else is (extra == 0).
void expect_covers(const Config& c, std::size_t renamed, std::size_t concrete, std::size_t extra, bool wide = true) {
  const lamport_check::Result r = lamport_check::compare(c, wide);
  ASSERT_TRUE(r.complete) << c.text();
  EXPECT_EQ(r.missing, 0u) << c.text() << "\n" << lamport_check::world_text(r.first_missing);
  EXPECT_EQ(r.renamed, renamed) << c.text();
  EXPECT_EQ(r.concrete, concrete) << c.text();
  EXPECT_EQ(r.extra(), extra) << c.text();
}

}  // namespace

TEST(LamportRenaming, HardenedOneInitiatorRetry) { expect_covers(hardened2(1), 2281, 2281, 0); }

TEST(LamportRenaming, HardenedTwoRetriesTwoDrops) {
  Config c = hardened2(2);
  c.drops = 2;
  expect_covers(c, 84157, 84157, 0);
}

TEST(LamportRenaming, HardenedCrashWithRepair) {
  Config c = hardened2(0);
  c.crashes = 1;
  c.repairs = 1;
  expect_covers(c, 99056, 99056, 0);
}

TEST(LamportRenaming, HardenedThreeRobots) {
  Config c = hardened2(0);
  c.robots = 3;
  expect_covers(c, 47666, 47666, 0);
}

// Without the wide steps the renaming is exact here; the wide steps add states no concrete run
// reaches (an over-approximation: the explorer stays sound, it may only see more than is there).
// The wide steps' successors need a gap of three or more, which two attempts per robot never leave.
TEST(LamportRenaming, PaperCountersWideStepsOverApproximate) {
  expect_covers(paper2(), 124493, 124493, 0, /*wide=*/false);
  expect_covers(paper2(), 139025, 124493, 14532, /*wide=*/true);
  // Concretely, every attempt started below the top lands in a gap of exactly two.
  const lamport_check::AttemptGaps g = lamport_check::attempt_gaps(paper2());
  EXPECT_EQ(g.fresh_starts, 496u);
  EXPECT_EQ(g.gap_two, 30u);
  EXPECT_EQ(g.gap_three_or_more, 0u);
}

// A hand-made state: robot 1 holds attempt 2 (its attempt 1 forgotten by everyone), robot 0 has
// heard of nothing. Robot 0's attempt takes 1, just below the renamed gap 0 -> 2, which stands for
// every gap of two or more: the narrow step leaves 1 right below 2, the wide one a gap of two.
TEST(LamportWideSteps, AttemptBelowGapOfTwoIsExploredTwice) {
  Config c = hardened2(0);
  c.initiators = 3;
  const Cluster<Node> cl(lamport_check::make_spec(c));
  World w = cl.initial();
  w.node[1].seq = 2;
  w.node[1].attempt = Attempt{2, 0, 1};
  cl.canonicalise(w);
  ASSERT_EQ(w.node[1].seq, 2u);  // already canonical: the gap of two stays
  std::vector<Action> narrow, wide;
  cl.for_each_action(w, [&](const Action& a) {
    if (a.kind != ActionKind::initiate) return;
    (a.wide ? wide : narrow).push_back(a);
  });
  // Robot 0 (highest 0, 1 missing, 2 present) gets wide variants; robot 1 (highest 2 = the top) none.
  ASSERT_FALSE(wide.empty());
  for (const Action& a : wide) EXPECT_EQ(a.robot, 0u);
  EXPECT_EQ(narrow.size(), 2 * cl.proposals().size());
  StepEffects eff;
  World n1, n2;
  n1.assign(w);
  n2.assign(w);
  Action a = wide.front();
  ASSERT_EQ(cl.apply(n2, a, eff), StepStatus::ok);
  a.wide = false;
  ASSERT_EQ(cl.apply(n1, a, eff), StepStatus::ok);
  EXPECT_EQ(n1.node[0].seq, 1u);
  EXPECT_EQ(n1.node[1].seq, 2u);  // gap exactly two before: 1 and 2 adjacent now
  EXPECT_EQ(n2.node[0].seq, 1u);
  EXPECT_EQ(n2.node[1].seq, 3u);  // gap three or more before: still a gap of two above the new value
  EXPECT_EQ(n2.node[1].attempt.seq, 3u);

  // Without renaming (concrete numbers) or with the wide steps switched off, no variant is listed.
  for (int k = 0; k < 2; ++k) {
    ClusterSpec s = lamport_check::make_spec(c);
    (k == 0 ? s.lamport_renaming : s.lamport_wide_steps) = false;
    const Cluster<Node> off(s);
    bool any = false;
    off.for_each_action(w, [&](const Action& b) { any = any || b.wide; });
    EXPECT_FALSE(any) << k;
  }

  // The replay file names the variant, and matching it finds that action, not the narrow one.
  json j = action_json(cl, w, wide.front());
  EXPECT_TRUE(j.value("wide", false));
  EXPECT_TRUE(match_action(cl, w, j).wide);
  j.erase("wide");
  EXPECT_FALSE(match_action(cl, w, j).wide);
  EXPECT_NE(step_text(cl, w, wide.front(), eff).find("wide"), std::string::npos);
}

// The explorer's fast path (apply_fingerprinted), exact and fingerprint modes, determinism
// re-execution and traces agree with the wide steps in play.
TEST(LamportWideSteps, ExplorerModesAgreeAndTracesReplay) {
  const ClusterSpec s = lamport_check::make_spec(paper2());
  const Cluster<Node> cl(s);
  SearchOptions det;
  det.check_determinism = true;
  det.liveness = false;
  SearchOptions exact;
  exact.exact = true;
  exact.liveness = false;
  const SearchResult a = Checker<Node>(cl, det).run(), b = Checker<Node>(cl, exact).run();
  EXPECT_EQ(a.states, 139025u);
  EXPECT_EQ(b.states, 139025u);
  EXPECT_EQ(a.find(Property::determinism)->verdict, Verdict::holds);
  // A shortest path to a state with a wide step enabled, then that step.
  absl::flat_hash_map<lamport_check::Key, std::pair<lamport_check::Key, std::uint16_t>> parent;
  std::vector<std::uint8_t> buf(cl.max_encoded_size() + 16);
  auto key = [&](const World& x) { return lamport_check::key_of(buf.data(), cl.encode(x, buf.data())); };
  std::vector<World> level{cl.initial()};
  const lamport_check::Key root = key(level[0]);
  parent[root] = {root, 0};
  Path path;
  World found;
  bool done = false;
  StepEffects eff;
  while (!level.empty() && !done) {
    std::vector<World> next;
    for (const World& w : level) {
      std::uint16_t k = 0;
      cl.for_each_action(w, [&](const Action& act) {
        const std::uint16_t index = k++;
        if (done) return;
        World nx;
        nx.assign(w);
        if (cl.apply(nx, act, eff) != StepStatus::ok) return;
        const lamport_check::Key from = key(w), to = key(nx);
        if (act.wide) {
          path.steps.push_back(index);
          for (lamport_check::Key at = from; at != root; at = parent[at].first) path.steps.push_back(parent[at].second);
          std::reverse(path.steps.begin(), path.steps.end());
          found.assign(nx);
          done = true;
          return;
        }
        if (parent.emplace(to, std::make_pair(from, index)).second) next.push_back(nx);
      });
      if (done) break;
    }
    level.swap(next);
  }
  ASSERT_TRUE(done);
  const auto run = Checker<Node>::replay(cl, path);
  ASSERT_TRUE(run.actions.back().wide);
  EXPECT_EQ(key(run.worlds.back()), key(found));
  const json file = replay_json(cl, make_trace(cl, path), Property::S1);
  EXPECT_TRUE(file.at("steps").back().value("wide", false));
  const ReplayOutcome back = run_replay<Node>(json::parse(file.dump()));
  EXPECT_EQ(back.steps, path.steps.size());
  EXPECT_NE(back.text.find("[wide:"), std::string::npos);
}
