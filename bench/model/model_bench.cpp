// roleswap-bench-model: the explorer's unique states per second (per CPU-second: the machine is
// shared) and bytes per state, for the base configuration of docs/verification.md and the largest one
// that completes there, and beside them SPIN's rate on the independent Promela model of the same
// abstraction, measured in the same run (spin -a, cc, ./pan as child processes; pan's "states, stored"
// and its CPU time from getrusage).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "roleswap/model/checker.hpp"

using namespace roleswap;
using namespace roleswap::model;

namespace {

// roleswap-check --robots 3 --initiators 0 --attempts 1 --resends 1 --retries R --proposals changing
ClusterSpec base(Variant v, std::uint8_t retries, bool fifo) {
  ClusterSpec s;
  s.team.variant = v;
  s.team.robots = 3;
  s.team.roles = 3;
  s.team.initial = TeamConfig::identity_assignment(3);
  s.team.timing.max_resends = 1;
  s.team.timing.lock_retries = retries;
  s.bounds.initiators = 1;
  s.bounds.attempts = 1;
  s.bounds.fifo = fifo;
  for (const Assignment& a : all_assignments(s.team))
    if (a != s.team.initial) s.proposals.push_back(a);
  return s;
}

void run_explorer(benchmark::State& st, const ClusterSpec& spec, bool compact, bool step_cache = true,
                  std::size_t workers = 1) {
  const Cluster<Node> c(spec);
  SearchResult r;
  for (auto _ : st) {
    SearchOptions opt;
    opt.liveness = false;
    opt.compact = compact;
    opt.step_cache = step_cache;
    opt.workers = workers;
    r = Checker<Node>(c, opt).run();
    benchmark::DoNotOptimize(r.states);
  }
  st.counters["states"] = static_cast<double>(r.states);
  st.counters["states_per_cpu_s"] = r.states_per_cpu_second;
  st.counters["states_per_s"] = r.states_per_second;
  st.counters["bytes_per_state"] = r.bytes_per_state;
  st.counters["trace_bytes_per_state"] = r.trace_bytes_per_state;
  st.counters["cached_steps"] = static_cast<double>(r.cached_steps) / static_cast<double>(r.transitions ? r.transitions : 1);
}

// The machine is shared and its speed drifts (the first runs of a process are often the slowest):
// each benchmark is repeated, and the report gives the median and the maximum of every column (for
// the rates: the best repetition).
double max_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }

// The docs' base configuration (hardened, 47,666 states).
void BM_ExplorerBase(benchmark::State& st) { run_explorer(st, base(Variant::hardened, 0, false), st.range(0) != 0); }
BENCHMARK(BM_ExplorerBase)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3)->Repetitions(5)
    ->ComputeStatistics("max", max_of)->ReportAggregatesOnly(true);

// The largest configuration of docs/verification.md that completes (hardened, --retries 1: 4.5 M states),
// in compaction mode, with the cache of local steps (/1/1) and without it (/1/0: the node code runs on
// every step; roleswap-check --no-step-cache).
void BM_ExplorerLargest(benchmark::State& st) {
  run_explorer(st, base(Variant::hardened, 1, false), st.range(0) != 0, st.range(1) != 0);
}
BENCHMARK(BM_ExplorerLargest)->Args({1, 1})->Args({1, 0})->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)
    ->ComputeStatistics("max", max_of)->ReportAggregatesOnly(true);

// The largest reduced configuration of docs/verification.md that completes: a crash and its repair
// with inert messages collected (roleswap-check --robots 3 --initiators 0 --attempts 1 --resends 1
// --retries 0 --proposals changing --crash 1 --repairs 1 --collect-inert; 2.7 M states), with the
// cache of local steps (/1) and without it (/0).
void BM_ExplorerReduced(benchmark::State& st) {
  ClusterSpec s = base(Variant::hardened, 0, false);
  s.bounds.crashes = 1;
  s.team.timing.max_repairs = 1;
  s.collect_inert = true;
  run_explorer(st, s, true, st.range(0) != 0);
}
BENCHMARK(BM_ExplorerReduced)->Arg(1)->Arg(0)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)
    ->ComputeStatistics("max", max_of)->ReportAggregatesOnly(true);

// The same configuration expanded by 1 and 2 workers (roleswap-check --workers N): compare the wall
// rate, states_per_s (states_per_cpu_s adds up every thread's CPU time).
void BM_ExplorerParallel(benchmark::State& st) {
  run_explorer(st, base(Variant::hardened, 1, false), true, true, static_cast<std::size_t>(st.range(0)));
}
BENCHMARK(BM_ExplorerParallel)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)->UseRealTime()
    ->ComputeStatistics("max", max_of)->ReportAggregatesOnly(true);

double children_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Ours and SPIN's on the same abstraction (--fifo: per-link FIFO channels, as the Promela model has).
void BM_ExplorerVersusSpin(benchmark::State& st) {
  char dir_template[] = "/tmp/roleswap-bench-spin-XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (!dir) {
    st.SkipWithError("mkdtemp failed");
    return;
  }
  const std::string d = dir;
  const std::string build = "cd " + d + " && spin -DHARDENED -a " ROLESWAP_PROMELA " > spin.log 2>&1 && cc -O2 -w -DSAFETY -DNOREDUCE -o pan pan.c";
  if (std::system(build.c_str()) != 0) {
    st.SkipWithError("spin -a / cc failed (is spin installed? scripts/install-deps.sh)");
    return;
  }
  const Cluster<Node> c(base(Variant::hardened, 0, true));
  SearchResult ours;
  double spin_states = 0, spin_cpu = 0, spin_elapsed = 0;
  for (auto _ : st) {
    SearchOptions opt;
    opt.liveness = false;
    ours = Checker<Node>(c, opt).run();
    const double before = children_cpu_seconds();
    std::FILE* p = popen(("cd " + d + " && ./pan -m1000000 2>&1").c_str(), "r");
    if (!p) {
      st.SkipWithError("cannot run pan");
      return;
    }
    char line[512];
    while (std::fgets(line, sizeof line, p)) {
      double v = 0;
      if (std::strstr(line, "states, stored") && std::sscanf(line, " %lf", &v) == 1) spin_states = v;
      if (std::sscanf(line, "pan: elapsed time %lf", &v) == 1) spin_elapsed = v;
    }
    pclose(p);
    spin_cpu = children_cpu_seconds() - before;
  }
  std::system(("rm -rf " + d).c_str());
  st.counters["ours_states"] = static_cast<double>(ours.states);
  st.counters["ours_states_per_cpu_s"] = ours.states_per_cpu_second;
  st.counters["ours_bytes_per_state"] = ours.bytes_per_state;
  st.counters["spin_states"] = spin_states;
  st.counters["spin_states_per_cpu_s"] = spin_cpu > 0 ? spin_states / spin_cpu : 0;
  st.counters["spin_states_per_s"] = spin_elapsed > 0 ? spin_states / spin_elapsed : 0;
  st.counters["ratio_cpu"] = spin_cpu > 0 && spin_states > 0 ? ours.states_per_cpu_second / (spin_states / spin_cpu) : 0;
}
BENCHMARK(BM_ExplorerVersusSpin)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)
    ->ComputeStatistics("max", max_of)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
