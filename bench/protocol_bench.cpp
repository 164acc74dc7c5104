#include <benchmark/benchmark.h>

#include "roleswap/roleswap.hpp"

static void BM_StateSize(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(sizeof(roleswap::NodeState));
  state.counters["state_bytes"] = sizeof(roleswap::NodeState);
}
BENCHMARK(BM_StateSize);
BENCHMARK_MAIN();
