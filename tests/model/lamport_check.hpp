// Checks the explorer's Lamport renaming against concrete numbers: a breadth-first search of the
// concrete state space (ClusterSpec::lamport_renaming off) and one of the renamed space, and the
// renaming of every concrete state looked up among the renamed states. The renamed explorer is exact
// when the two sets are equal: `missing` renamed concrete states would be states the explorer never
// sees (an unsound "holds"), `extra` renamed states no concrete run reaches (spurious ones).
// Used by lamport_test.cpp (small configurations) and lamport_search.cpp (bigger ones).
#pragma once

#include <xxhash.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <absl/container/flat_hash_set.h>

#include "roleswap/model/cluster.hpp"

namespace roleswap::model::lamport_check {

struct Config {
  int robots = 2;
  std::uint32_t initiators = 1;  ///< bit per robot
  int attempts = 1, retries = 0, resends = 1, drops = 0, dups = 0, crashes = 0, repairs = 1;
  Variant variant = Variant::hardened;
  std::string text() const {
    char b[160];
    std::snprintf(b, sizeof b, "%s robots %d initiators 0x%x attempts %d retries %d resends %d drops %d dups %d crashes %d repairs %d",
                  to_string(variant), robots, initiators, attempts, retries, resends, drops, dups, crashes, repairs);
    return b;
  }
};

inline ClusterSpec make_spec(const Config& c) {
  ClusterSpec s;
  s.team.variant = c.variant;
  s.team.robots = static_cast<std::uint8_t>(c.robots);
  s.team.roles = static_cast<std::uint8_t>(c.robots);
  s.team.initial = TeamConfig::identity_assignment(static_cast<std::uint8_t>(c.robots));
  s.team.timing.max_resends = static_cast<std::uint8_t>(c.resends);
  s.team.timing.lock_retries = static_cast<std::uint8_t>(c.retries);
  s.team.timing.max_repairs = static_cast<std::uint8_t>(c.repairs);
  s.bounds.initiators = c.initiators;
  s.bounds.attempts = static_cast<std::uint8_t>(c.attempts);
  s.bounds.drops = static_cast<std::uint8_t>(c.drops);
  s.bounds.dups = static_cast<std::uint8_t>(c.dups);
  s.bounds.crashes = static_cast<std::uint8_t>(c.crashes);
  // Every assignment but the initial one (roleswap-check's --proposals changing).
  for (const Assignment& a : all_assignments(s.team))
    if (a != s.team.initial) s.proposals.push_back(a);
  return s;
}

using Key = std::pair<std::uint64_t, std::uint64_t>;  // 128-bit hash of a canonical encoding
inline Key key_of(const std::uint8_t* rec, std::size_t len) {
  const XXH128_hash_t h = XXH3_128bits(rec, len);
  return {h.low64, h.high64};
}

// Breadth-first search with Cluster::apply (the reference path, not the explorer's fast path);
// each(World) for every new state. Returns false if the limit was reached first.
template <class Each>
bool bfs(const Cluster<Node>& c, std::size_t limit, absl::flat_hash_set<Key>& seen, Each&& each) {
  std::vector<std::uint8_t> buf(c.max_encoded_size() + 16);
  std::vector<std::vector<std::uint8_t>> level, next;
  World w = c.initial();
  auto visit = [&](const World& x) {
    const std::size_t len = c.encode(x, buf.data());
    if (!seen.insert(key_of(buf.data(), len)).second) return;
    next.emplace_back(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(len));
    each(x);
  };
  visit(w);
  World cur, nx;
  StepEffects eff;
  while (!next.empty()) {
    level.swap(next);
    next.clear();
    for (const auto& rec : level) {
      if (seen.size() >= limit) return false;
      c.decode(rec.data(), cur);
      c.for_each_action(cur, [&](const Action& a) {
        nx.assign(cur);
        if (c.apply(nx, a, eff) == StepStatus::blocked) return;
        visit(nx);
      });
    }
    level.clear();
    level.shrink_to_fit();
  }
  return true;
}

struct Result {
  bool complete = false;
  std::size_t renamed = 0;   ///< states of the renamed explorer
  std::size_t concrete = 0;  ///< concrete states
  std::size_t images = 0;    ///< distinct renamings of concrete states
  std::size_t missing = 0;   ///< renamed concrete states the renamed explorer does not reach
  std::size_t extra() const { return renamed - (images - missing); }
  bool exact() const { return complete && missing == 0 && extra() == 0; }
  World first_missing{};     ///< a concrete state whose renaming is missing (if any)
};

inline Result compare(const Config& cfg, bool wide_steps = true, std::size_t limit = 50'000'000) {
  ClusterSpec sa = make_spec(cfg);
  sa.lamport_wide_steps = wide_steps;
  ClusterSpec sc = sa;
  sc.lamport_renaming = false;
  const Cluster<Node> A(sa), C(sc);
  Result r;
  absl::flat_hash_set<Key> renamed, concrete, images;
  const bool a_done = bfs(A, limit, renamed, [](const World&) {});
  r.renamed = renamed.size();
  std::vector<std::uint8_t> buf(A.max_encoded_size() + 16);
  bool have = false;
  World x;
  const bool c_done = bfs(C, limit, concrete, [&](const World& w) {
    x.assign(w);
    A.canonicalise(x);
    const Key k = key_of(buf.data(), A.encode(x, buf.data()));
    if (!images.insert(k).second) return;
    if (!renamed.contains(k)) {
      if (!have) r.first_missing.assign(w);
      have = true;
      ++r.missing;
    }
  });
  r.concrete = concrete.size();
  r.images = images.size();
  r.complete = a_done && c_done;
  return r;
}

// Concrete numbers: every step that starts an attempt with a new value x below the top, by the gap
// it lands in (the next value above x - 1 is x + 1: gap two; above that: three or more, the case
// the wide steps stand for).
struct AttemptGaps {
  std::size_t concrete = 0, fresh_starts = 0, gap_two = 0, gap_three_or_more = 0;
};
inline AttemptGaps attempt_gaps(const Config& cfg, std::size_t limit = 50'000'000) {
  ClusterSpec sc = make_spec(cfg);
  sc.lamport_renaming = false;
  const Cluster<Node> C(sc);
  absl::flat_hash_set<Key> seen;
  AttemptGaps g;
  World nx;
  StepEffects eff;
  std::vector<std::uint32_t> vals;
  bfs(C, limit, seen, [&](const World& w) {
    vals.clear();
    for (RobotId r = 0; r < w.robots; ++r)
      for (std::uint32_t v : {w.node[r].attempt.seq, w.node[r].last_decided.seq, w.node[r].seq, w.durable[r].promised.seq,
                              w.durable[r].last_decided.seq})
        vals.push_back(v);
    for (std::size_t i = 0; i < w.nmsg; ++i) {
      vals.push_back(w.net[i].msg.attempt.seq);
      vals.push_back(w.net[i].msg.hint_seq);
    }
    C.for_each_action(w, [&](const Action& a) {
      if (a.kind != ActionKind::initiate && a.kind != ActionKind::timer) return;
      nx.assign(w);
      if (C.apply(nx, a, eff) != StepStatus::ok) return;
      const std::uint32_t x = nx.node[a.robot].seq;
      bool present = false;
      std::uint32_t above = UINT32_MAX;
      for (std::uint32_t v : vals) {
        present = present || v == x;
        if (v > x && v < above) above = v;
      }
      if (present) return;
      ++g.fresh_starts;
      if (above == UINT32_MAX) return;
      ++(above == x + 1 ? g.gap_two : g.gap_three_or_more);
    });
  });
  g.concrete = seen.size();
  return g;
}

inline std::string world_text(const World& w) {
  std::string s;
  char b[200];
  for (RobotId r = 0; r < w.robots; ++r) {
    std::snprintf(b, sizeof b, "  robot %u: phase %s seq %u attempt %u.%u.%u decided %u promised %u\n", r,
                  to_string(w.node[r].phase), w.node[r].seq, w.node[r].attempt.seq, w.node[r].attempt.incarnation,
                  w.node[r].attempt.initiator, w.node[r].last_decided.seq, w.durable[r].promised.seq);
    s += b;
  }
  for (std::size_t i = 0; i < w.nmsg; ++i) {
    const Message& m = w.net[i].msg;
    std::snprintf(b, sizeof b, "  msg %u->%u %s attempt %u hint %u\n", m.from, m.to, to_string(m.type), m.attempt.seq,
                  m.hint_seq);
    s += b;
  }
  return s;
}

}  // namespace roleswap::model::lamport_check
