// The protocol core's speed and size: messages handled per second and bytes of state.
//   build/bench/roleswap-bench-protocol [--benchmark_format=json]
#include <benchmark/benchmark.h>

#include <vector>

#include "roleswap/roleswap.hpp"

namespace {

using namespace roleswap;

TeamConfig team_of(std::uint8_t n) {
  TeamConfig cfg;
  cfg.robots = n;
  cfg.roles = n;
  cfg.initial = TeamConfig::identity_assignment(n);
  return cfg;
}

Assignment rotated(std::uint8_t n, std::uint8_t by) {
  Assignment a;
  for (std::uint8_t r = 0; r < n; ++r) a[r] = static_cast<RoleId>((r + by) % n);
  return a;
}

// Whole uncontended swaps over a FIFO in-memory network: every message is encoded, decoded and
// handed to its receiver, as a transport would. Reports messages handled per second.
void BM_SwapCycle(benchmark::State& state, Variant variant) {
  const auto n = static_cast<std::uint8_t>(state.range(0));
  TeamConfig cfg = team_of(n);
  cfg.variant = variant;
  std::vector<Node> team;
  for (RobotId r = 0; r < n; ++r) team.emplace_back(cfg, r, r + 1);
  std::vector<Message> queue;
  queue.reserve(4 * kMaxRobots);
  std::int64_t messages = 0;
  std::uint8_t shift = 1;
  TimeUs now = 0;
  Output out;
  for (auto _ : state) {
    out.clear();
    team[0].initiate(rotated(n, shift), now, out);
    shift = static_cast<std::uint8_t>(shift % (n - 1) + 1);
    queue.assign(out.messages.begin(), out.messages.end());
    for (std::size_t i = 0; i < queue.size(); ++i) {
      const WireBuffer bytes = encode(queue[i], n);
      const Decoded d = decode(bytes, cfg);
      out.clear();
      team[d.message.to].receive(d.message, now, out);
      for (const Message& m : out.messages) queue.push_back(m);
    }
    messages += static_cast<std::int64_t>(queue.size());
    now += 1'000'000;  // let paper participants' lock timers lapse between swaps
    for (Node& node : team) {
      out.clear();
      node.tick(now, out);
    }
    for (Node& node : team) node = Node(cfg, node.state());
  }
  state.counters["messages_per_second"] = benchmark::Counter(static_cast<double>(messages), benchmark::Counter::kIsRate);
  state.counters["messages_per_swap"] = static_cast<double>(messages) / static_cast<double>(state.iterations());
}

// One message handled by one node (a duplicate ACKSWAP at a committing initiator: the hot path of a
// model checker re-exploring states), without encoding.
void BM_Receive(benchmark::State& state) {
  TeamConfig cfg = team_of(4);
  Node initiator(cfg, 0, 1);
  Output out;
  initiator.initiate(rotated(4, 1), 0, out);
  Message ack;
  ack.type = MsgType::ack_lock;
  ack.team = cfg.team_id;
  ack.to = 0;
  ack.attempt = initiator.attempt();
  const Node start = initiator;
  for (auto _ : state) {
    Node n = start;
    for (RobotId r = 1; r < 4; ++r) {
      ack.from = r;
      ack.role = r;
      out.clear();
      n.receive(ack, 0, out);
    }
    benchmark::DoNotOptimize(n);
  }
  state.counters["messages_per_second"] = benchmark::Counter(3.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_EncodeDecode(benchmark::State& state) {
  TeamConfig cfg = team_of(4);
  Message m;
  m.type = MsgType::swap;
  m.team = cfg.team_id;
  m.from = 1;
  m.to = 2;
  m.attempt = Attempt{7, 0, 1};
  m.plan = rotated(4, 1);
  for (auto _ : state) {
    const WireBuffer b = encode(m, 4);
    benchmark::DoNotOptimize(decode(b, cfg));
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_StateHash(benchmark::State& state) {
  TeamConfig cfg = team_of(4);
  Node n(cfg, 1, 3);
  for (auto _ : state) benchmark::DoNotOptimize(n.hash());
  state.counters["state_bytes"] = sizeof(NodeState);
  state.counters["encoded_bytes"] = NodeState::kEncodedSize;
}

}  // namespace

BENCHMARK_CAPTURE(BM_SwapCycle, hardened, Variant::hardened)->Arg(4)->Arg(11)->Arg(16);
BENCHMARK_CAPTURE(BM_SwapCycle, paper_resend, Variant::paper_resend)->Arg(4)->Arg(11);
BENCHMARK(BM_Receive);
BENCHMARK(BM_EncodeDecode);
BENCHMARK(BM_StateHash);
BENCHMARK_MAIN();
