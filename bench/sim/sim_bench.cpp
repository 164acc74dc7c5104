// Real-time factor of simulated matches, reported beside the physics integrity counters (speed
// that breaks integrity does not count). Run:
//   build/bench/sim/roleswap-bench-sim --benchmark_counters_tabular=true
// Each iteration plays a 4-against-4 match (basic vs chase) of kSeconds simulated seconds.
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <chrono>

#include "roleswap/sim/match.hpp"

namespace {

using namespace roleswap::sim;

constexpr double kSeconds = 20.0;

// CPU time of this process: the machine is shared, and the target is "on one core".
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

void play(benchmark::State& state, MatchConfig config) {
  config.seconds = kSeconds;
  config.world.profile = true;
  double sim = 0, wall = 0, cpu = 0;
  IntegrityCounters integrity;
  WorldStats stats;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    config.seed = seed++;
    Match m(config, TeamRegistry::instance().make("basic", config.world.robots_per_team, 1),
            TeamRegistry::instance().make("chase", config.world.robots_per_team, 2));
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    m.run();
    cpu += cpu_seconds() - c0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim += m.world().time();
    const IntegrityCounters& i = m.world().integrity();
    integrity.nan += i.nan;
    integrity.flipped += i.flipped;
    integrity.ball_out += i.ball_out;
    integrity.hitch_past_stop += i.hitch_past_stop;
    const WorldStats& s = m.world().stats();
    stats.steps += s.steps;
    stats.contacts += s.contacts;
    stats.narrow_tests += s.narrow_tests;
    stats.collide_ns += s.collide_ns;
    stats.ground_ns += s.ground_ns;
    stats.solve_ns += s.solve_ns;
    stats.check_ns += s.check_ns;
    stats.max_hitch_gap = std::max(stats.max_hitch_gap, s.max_hitch_gap);
    stats.max_penetration = std::max(stats.max_penetration, s.max_penetration);
  }
  const double steps = static_cast<double>(stats.steps);
  state.counters["rtf_cpu"] = sim / cpu;
  state.counters["rtf_wall"] = sim / wall;
  state.counters["us/step"] = cpu / steps * 1e6;
  state.counters["collide%"] = 100.0 * static_cast<double>(stats.collide_ns) * 1e-9 / wall;
  state.counters["ground%"] = 100.0 * static_cast<double>(stats.ground_ns) * 1e-9 / wall;
  state.counters["solve%"] = 100.0 * static_cast<double>(stats.solve_ns) * 1e-9 / wall;
  state.counters["contacts/step"] = static_cast<double>(stats.contacts) / steps;
  state.counters["hitch_gap_mm"] = stats.max_hitch_gap * 1e3;
  state.counters["max_depth_mm"] = stats.max_penetration * 1e3;
  state.counters["nan"] = static_cast<double>(integrity.nan);
  state.counters["flipped"] = static_cast<double>(integrity.flipped);
  state.counters["ball_out"] = static_cast<double>(integrity.ball_out);
  state.counters["hitch"] = static_cast<double>(integrity.hitch_past_stop);
}

MatchConfig base() { return MatchConfig{}; }

void BM_Match4v4_Default(benchmark::State& s) { play(s, base()); }

void BM_Match4v4_Iterations(benchmark::State& s) {
  MatchConfig c = base();
  c.world.physics.quickstep_iterations = static_cast<int>(s.range(0));
  play(s, c);
}

void BM_Match4v4_Space(benchmark::State& s) {
  MatchConfig c = base();
  c.world.space = static_cast<SpaceKind>(s.range(0));
  s.SetLabel(s.range(0) == 0 ? "simple" : s.range(0) == 1 ? "hash" : "sweep_and_prune");
  play(s, c);
}

void BM_Match4v4_PhysicsHz(benchmark::State& s) {
  MatchConfig c = base();
  c.world.physics.step = 1.0 / static_cast<double>(s.range(0));
  play(s, c);
}

void BM_Match4v4_NoTrailer(benchmark::State& s) {
  MatchConfig c = base();
  c.world.robot.with_trailer = false;
  play(s, c);
}

void BM_Match4v4_TrailerRollingMu(benchmark::State& s) {
  MatchConfig c = base();
  c.world.robot.trailer_rolling_mu = static_cast<double>(s.range(0)) / 1000.0;  // 0 drops a row per wheel
  play(s, c);
}

void BM_Match4v4_ContactsPerPair(benchmark::State& s) {
  MatchConfig c = base();
  c.world.physics.max_contacts_per_pair = static_cast<int>(s.range(0));
  play(s, c);
}

// Solver convergence on the hardest case for the drive model: a robot spinning in place with its
// hitch at the stop, dragging the trailer round (wheel traction against the trailer wheels' side
// grip). Reports the mean yaw rate over 6 s (converged value at high iteration counts) and the
// curvature error of a steady turn (vl 0.3, vr 0.5 m/s) against kappa = (vr - vl) / (track v).
void BM_SolverConvergence(benchmark::State& state) {
  const int iterations = static_cast<int>(state.range(0));
  double yaw_rate = 0, kappa_err = 0, hitch_gap = 0;
  for (auto _ : state) {
    WorldConfig c;
    c.robots_per_team = 1;
    c.physics.quickstep_iterations = iterations;
    World w(c);
    w.place_robot(0, {0, 0, 0});
    w.place_robot(1, {3.5, 2.0, 0});
    w.place_ball(-3.5, -2.0);
    w.set_wheel_command(0, -0.5, 0.5);
    double turned = 0, last = 0;
    for (int i = 0; i < 6000; ++i) {
      w.step();
      const double th = w.robot(0).pose.theta;
      turned += wrap_angle(th - last);
      last = th;
    }
    yaw_rate = turned / 6.0;
    hitch_gap = w.stats().max_hitch_gap;
    World w2(c);
    w2.place_robot(0, {0, 0, 0});
    w2.place_robot(1, {3.5, 2.0, 0});
    w2.place_ball(-3.5, -2.0);
    w2.set_wheel_command(0, 0.3, 0.5);
    for (int i = 0; i < 1500; ++i) w2.step();
    const RobotState s = w2.robot(0);
    const double ideal = 0.2 / (c.robot.wheel_track * 0.4);
    kappa_err = 100.0 * (s.yaw_rate / s.speed - ideal) / ideal;
  }
  state.counters["spin_drag_rad_s"] = yaw_rate;
  state.counters["kappa_err%"] = kappa_err;
  state.counters["hitch_gap_mm"] = hitch_gap * 1e3;
}

// The straightforward model: every wheel a body on a hinge (velocity motors on the driven ones).
void BM_Match4v4_WheelBodies(benchmark::State& s) {
  MatchConfig c = base();
  c.world.wheels = WheelModel::bodies;
  c.world.physics.quickstep_iterations = static_cast<int>(s.range(0));
  play(s, c);
}

}  // namespace

BENCHMARK(BM_Match4v4_WheelBodies)->Arg(10)->Arg(20)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_SolverConvergence)->Arg(5)->Arg(6)->Arg(8)->Arg(10)->Arg(20)->Arg(40)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Match4v4_TrailerRollingMu)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Match4v4_ContactsPerPair)->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Match4v4_Default)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Match4v4_Iterations)->Arg(5)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Match4v4_Space)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Match4v4_PhysicsHz)->Arg(500)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Match4v4_NoTrailer)->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
