// A node as a value: size, copies, equality, stable hash and canonical encoding.
#include <gtest/gtest.h>

#include <set>

#include "team_harness.hpp"

namespace roleswap::testing {
namespace {

TEST(NodeValue, StateFitsInSixtyFourBytes) {
  EXPECT_LE(sizeof(NodeState), 64u);
  EXPECT_LE(sizeof(Node), 72u);  // plus the shared config pointer
}

TEST(NodeValue, CopiesAreEqualAndIndependent) {
  TeamConfig cfg = four_robots();
  Node a(cfg, 1, 5);
  Node b = a;
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.hash(), b.hash());
  Output out;
  b.initiate(paper_swap(), 0, out);
  EXPECT_NE(a, b);
  EXPECT_NE(a.hash(), b.hash());
  EXPECT_EQ(a.phase(), Phase::idle);
}

TEST(NodeValue, RebuiltFromStateBehavesTheSame) {
  TeamConfig cfg = four_robots();
  TestTeam team(cfg);
  team.initiate(1, paper_swap());
  team.deliver_rounds(3);
  Node copy(team.config(), team.node(2).state());
  EXPECT_EQ(copy, team.node(2));
  Output a, b;
  copy.tick(10'000'000, a);
  team.node(2).tick(10'000'000, b);
  EXPECT_EQ(copy, team.node(2));
  EXPECT_EQ(a.messages.size(), b.messages.size());
}

TEST(NodeValue, HashIsStableAcrossBuilds) {
  // Pinned value: a changed hash means stored fingerprints and trace files no longer match.
  TeamConfig cfg = four_robots();
  Node n(cfg, 2, 42);
  EXPECT_EQ(n.hash(), 0xdec74e0b41a2424eull) << std::hex << n.hash();
}

TEST(NodeValue, EncodingIsCanonical) {
  NodeState s;
  s.self = 1;
  s.role = 2;
  std::uint8_t a[NodeState::kEncodedSize], b[NodeState::kEncodedSize];
  s.encode(a);
  NodeState t = s;
  t.encode(b);
  EXPECT_TRUE(std::equal(a, a + NodeState::kEncodedSize, b));
  t.role = 3;
  t.encode(b);
  EXPECT_FALSE(std::equal(a, a + NodeState::kEncodedSize, b));
}

TEST(NodeValue, DistinctStatesOfARunHashDistinctly) {
  TestTeam team(four_robots());
  team.initiate(1, paper_swap());
  std::set<std::uint64_t> hashes;
  std::set<std::vector<std::uint8_t>> encodings;
  while (!team.in_flight().empty()) {
    team.deliver(0);
    for (RobotId r = 0; r < 4; ++r) {
      std::vector<std::uint8_t> e(NodeState::kEncodedSize);
      team.node(r).state().encode(e.data());
      if (encodings.insert(e).second) hashes.insert(team.node(r).hash());
    }
  }
  EXPECT_EQ(hashes.size(), encodings.size());
}

}  // namespace
}  // namespace roleswap::testing
