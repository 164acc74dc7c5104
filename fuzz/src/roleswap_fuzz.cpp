// roleswap-fuzz: the chaos fuzzer's command line (contract in docs/fuzzing.md).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "roleswap/cli.hpp"
#include "roleswap/fuzz/engine.hpp"
#include "roleswap/fuzz/report.hpp"

using namespace roleswap;
using namespace roleswap::fuzz;
using nlohmann::json;

namespace {

int replay_main(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "roleswap-fuzz: cannot read %s\n", path.c_str());
    return 2;
  }
  ReplayFile f;
  try {
    f = parse_replay(json::parse(in));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roleswap-fuzz: %s: %s\n", path.c_str(), e.what());
    return 2;
  }
  const ReplayResult r = Engine<>::replay(f.team, f.seed, f.steps);
  std::printf("%s", steps_text(f.team, r.executed).c_str());
  if (r.violation == Violation::none) {
    std::printf("no violation in %zu steps (the file names %s)\n", r.executed.size(), to_string(f.property));
    return 0;
  }
  std::printf("%s violated at step %zu: %s\n", to_string(r.violation), r.violation_step + 1, r.detail.c_str());
  return 1;
}

/// "0,2" -> a bit per robot; throws on anything but robot ids below `robots`.
std::uint16_t parse_robot_set(const std::vector<std::string>& items, int robots) {
  std::uint16_t mask = 0;
  for (const std::string& it : items) {
    std::size_t used = 0;
    int r = -1;
    try {
      r = std::stoi(it, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != it.size() || r < 0 || r >= robots)
      throw CLI::ValidationError("--initiators", "must list robot ids 0.." + std::to_string(robots - 1) + ", e.g. 0,2");
    mask = static_cast<std::uint16_t>(mask | (1u << r));
  }
  return mask;
}
std::uint8_t parse_shapes(const std::vector<std::string>& items) {
  std::uint8_t mask = 0;
  for (const std::string& it : items) {
    bool found = false;
    for (std::uint8_t k = 0; k < kPartitionShapeCount; ++k)
      if (it == to_string(static_cast<PartitionShape>(k))) mask = static_cast<std::uint8_t>(mask | (1u << k)), found = true;
    if (!found)
      throw CLI::ValidationError("--partition-shapes",
                                 "must list isolate-one, majority-minority, majorities-ring, bridge, one-way");
  }
  return mask;
}
std::uint8_t parse_check(const std::vector<std::string>& items) {
  std::uint8_t mask = 0;
  for (const std::string& it : items) {
    bool found = false;
    for (Violation v : {Violation::S1, Violation::S2, Violation::S3, Violation::liveness})
      if (it == to_string(v)) mask = static_cast<std::uint8_t>(mask | (1u << static_cast<unsigned>(v))), found = true;
    if (!found) throw CLI::ValidationError("--check", "must list S1, S2, S3, liveness");
  }
  return mask;
}

Variant parse_variant(const std::string& s) {
  for (Variant v : {Variant::hardened, Variant::paper_resend, Variant::paper_rollback})
    if (s == to_string(v)) return v;
  throw CLI::ValidationError("--variant", "must be hardened, paper-resend or paper-rollback");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roleswap-fuzz: the chaos fuzzer (seeded loss, delay, duplication, partitions, clock skew, crashes)"};
  std::string variant = "hardened", json_out, replay_file, replay_dir = ".", delay;
  int robots = 4;
  std::uint64_t runs = 0, seed = 1;
  double seconds = 0, loss = 0, dup = 0, crash = 0, partition = 0, skew = 0, run_seconds = 3.0;
  bool reorder = false, swarm = false, liveness = false, no_shrink = false;
  std::uint32_t pct = 0;
  double fault_points = 0;
  double pct_slot_ms = 20;
  // The targeted settings (tests/fuzz/engine_test.cpp's mutant tests reproduce with these).
  std::vector<std::string> initiator_items, shape_items, check_items;
  double initiate_ms = 400, jitter_ms = -1, partition_ms = -1, downtime_ms = -1, dup_lag_ms = -1;
  int resends = -1, retries = -1;
  bool no_repair = false;
  app.add_option("--variant", variant, "hardened | paper-resend | paper-rollback");
  auto* robots_opt = app.add_option("--robots", robots, "team size, 2..16")->check(CLI::Range(2, 16));
  auto* runs_opt = app.add_option("--runs", runs, "number of seeded runs");
  auto* seconds_opt = app.add_option("--seconds", seconds, "run for this much wall time")->check(CLI::PositiveNumber);
  runs_opt->excludes(seconds_opt);
  app.add_option("--seed", seed, "first seed (run i uses seed + i)");
  app.add_option("--loss", loss, "independent loss per message, 0..1")->check(CLI::Range(0.0, 1.0));
  app.add_option("--dup", dup, "duplication chance per message, 0..1")->check(CLI::Range(0.0, 1.0));
  app.add_flag("--reorder", reorder, "let messages overtake each other (delay jitter)");
  app.add_option("--delay-ms", delay, "latency LO..HI in ms (min LO, exponential tail capped at HI)");
  app.add_option("--crash", crash, "crashes per robot per simulated second, 0..100")->check(CLI::Range(0.0, 100.0));
  app.add_option("--partition", partition, "partitions per simulated second, 0..100")->check(CLI::Range(0.0, 100.0));
  app.add_option("--clock-skew", skew, "clock drift up to PPM (and offsets up to 10 ms)")->check(CLI::Range(0.0, 100000.0));
  app.add_flag("--swarm", swarm, "each run's seed draws every fault setting (and the team size unless --robots)");
  app.add_flag("--liveness", liveness, "faults stop after the run time; then locks released, roles held within a bound");
  app.add_option("--json", json_out, "write the JSON report to FILE, or - for stdout");
  app.add_option("--replay", replay_file, "re-execute a replay file")->check(CLI::ExistingFile);
  app.add_option("--replay-dir", replay_dir, "where replay files of violations are written");
  app.add_option("--run-seconds", run_seconds, "simulated seconds per run")->check(CLI::Range(0.01, 3600.0));
  app.add_flag("--no-shrink", no_shrink, "write the whole failing trace, unshrunk");
  app.add_option("--pct", pct, "PCT-style priority scheduling with this depth (0 = off): robot priorities, depth-1 change points")
      ->check(CLI::Range(0, 64));
  app.add_option("--fault-points", fault_points,
                 "share of the core's fault points (early timer, swallowed ack) switched on per run, 0..1")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--pct-slot-ms", pct_slot_ms, "PCT: extra delay per priority rank, ms")->check(CLI::Range(0.0, 10000.0));
  app.add_option("--initiators", initiator_items, "robots that initiate swaps, e.g. 0,2 (default all)")->delimiter(',');
  app.add_option("--initiate-ms", initiate_ms, "mean time between one robot's initiations, ms (default 400)")
      ->check(CLI::Range(0.001, 600000.0));
  app.add_option("--resends", resends, "protocol timing: max_resends of SWAP/outcome (default: the core's 3)")->check(CLI::Range(0, 20));
  app.add_option("--retries", retries, "protocol timing: lock_retries after an aborted lock phase (default: the core's 2)")
      ->check(CLI::Range(0, 20));
  app.add_flag("--no-repair", no_repair, "hardened: switch off automatic repair of a missing role");
  app.add_option("--jitter-ms", jitter_ms, "with --reorder: delay jitter, ms (default 2, or HI-LO of --delay-ms)")
      ->check(CLI::Range(0.0, 60000.0));
  app.add_option("--partition-ms", partition_ms, "mean partition duration, ms (default 500)")->check(CLI::Range(1.0, 600000.0));
  app.add_option("--partition-shapes", shape_items, "partition shapes, e.g. one-way,bridge (default all)")
      ->delimiter(',');
  app.add_option("--crash-downtime-ms", downtime_ms, "mean downtime of a crashed robot, ms (default 200)")
      ->check(CLI::Range(1.0, 600000.0));
  app.add_option("--dup-lag-ms", dup_lag_ms, "a duplicate arrives up to this long after the copy before, ms (default 200)")
      ->check(CLI::Range(0.0, 60000.0));
  app.add_option("--check", check_items, "properties checked, e.g. S1,S3 (default S1,S2,S3,liveness)")->delimiter(',');
  if (const auto stop = roleswap::cli::parse_command_line(app, argc, argv)) return *stop;
  if (replay_file.empty() && runs == 0 && seconds == 0)
    return roleswap::cli::usage_error("roleswap-fuzz", "one of --runs or --seconds is required");
  if (!replay_file.empty()) return replay_main(replay_file);

  FaultConfig base;
  TeamConfig team;
  std::uint16_t initiators = 0xFFFF;
  std::uint8_t check = 0xFF;
  try {
    team.variant = parse_variant(variant);
    base.loss = loss;
    base.dup = dup;
    base.reorder = reorder;
    if (!delay.empty()) {
      const auto range = parse_ms_range(delay, 60'000);
      if (!range) throw CLI::ValidationError("--delay-ms", "must be LO..HI milliseconds with 0 <= LO <= HI <= 60000, e.g. 1..20");
      base.min_delay_us = range->first;
      base.max_delay_us = range->second;
      base.mean_extra_delay_us = (base.max_delay_us - base.min_delay_us) / 2;
      if (reorder) base.jitter_us = base.max_delay_us - base.min_delay_us;
    } else if (reorder) {
      base.jitter_us = 2000;
    }
    if (reorder && jitter_ms >= 0) base.jitter_us = static_cast<TimeUs>(jitter_ms * 1000);
    if (partition_ms > 0) base.partition_mean_us = static_cast<TimeUs>(partition_ms * 1000);
    if (!shape_items.empty()) base.partition_shapes = parse_shapes(shape_items);
    if (downtime_ms > 0) base.crash_mean_downtime_us = static_cast<TimeUs>(downtime_ms * 1000);
    if (dup_lag_ms >= 0) base.dup_max_lag_us = static_cast<TimeUs>(dup_lag_ms * 1000);
    if (resends >= 0) team.timing.max_resends = static_cast<std::uint8_t>(resends);
    if (retries >= 0) team.timing.lock_retries = static_cast<std::uint8_t>(retries);
    if (no_repair) team.timing.auto_repair = false;
    if (!initiator_items.empty()) {
      if (swarm && !robots_opt->count()) throw CLI::ValidationError("--initiators", "with --swarm needs --robots");
      initiators = parse_robot_set(initiator_items, robots);
    }
    if (!check_items.empty()) check = parse_check(check_items);
    base.crash_per_s = crash;
    base.partition_per_s = partition;
    base.max_drift_ppm = skew;
    base.max_clock_offset_us = skew > 0 ? 10'000 : 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "roleswap-fuzz: %s\n", e.what());
    return 2;
  }

  json violations = json::array();
  std::uint64_t steps = 0, messages = 0, done = 0;
  SwapStats swaps;
  std::array<std::uint64_t, kFaultSiteCount> point_hits{};
  std::uint64_t runs_with_points = 0;
  std::array<std::uint16_t, 8> coverage{};
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  TimeUs bound = 0;
  std::string first_config;
  std::optional<Engine<>> engine;
  for (std::uint64_t i = 0; runs ? i < runs : elapsed() < seconds; ++i) {
    const std::uint64_t s = seed + i;
    FaultConfig faults = base;
    if (swarm) faults = robots_opt->count() ? FaultConfig::swarm(s, static_cast<std::uint8_t>(robots)) : FaultConfig::swarm(s);
    else faults.robots = static_cast<std::uint8_t>(robots);
    faults.seed = s;
    RunOptions opt;
    opt.team = team;
    opt.team.robots = opt.team.roles = faults.robots;
    opt.team.initial = TeamConfig::identity_assignment(faults.robots);
    opt.seed = s;
    opt.duration_us = static_cast<TimeUs>(run_seconds * 1e6);
    opt.initiate_mean_us = static_cast<TimeUs>(initiate_ms * 1000);
    opt.initiators = initiators;
    opt.check = check;
    if (liveness) faults.faults_until_us = opt.duration_us;
    opt.faults = faults;
    opt.liveness = liveness;
    opt.schedule.pct_depth = pct;
    opt.fault_points.share = fault_points;
    opt.schedule.pct_slot_us = static_cast<TimeUs>(pct_slot_ms * 1000);
    if (const std::string err = faults.validate(); !err.empty()) {
      std::fprintf(stderr, "roleswap-fuzz: %s\n", err.c_str());
      return 2;
    }
    if (i == 0) first_config = faults.describe();
    // Runs go untraced (the hot path then records nothing); a failing seed runs again with the trace
    // on, which gives the same run: every choice comes from the seed.
    opt.record = false;
    if (engine) engine->reset(opt);
    else engine.emplace(opt);
    bound = engine->options().liveness_bound_us;
    RunResult r = engine->run();
    ++done;
    steps += r.steps;
    messages += r.messages;
    swaps.attempted += r.swaps.attempted;
    swaps.committed += r.swaps.committed;
    swaps.aborted += r.swaps.aborted;
    swaps.rolled_back += r.swaps.rolled_back;
    swaps.roleless_robot_seconds += r.swaps.roleless_robot_seconds;
    for (std::size_t k = 0; k < 8; ++k) coverage[k] |= r.coverage[k];
    for (std::size_t k = 0; k < kFaultSiteCount; ++k) point_hits[k] += r.fault_point_hits[k];
    runs_with_points += r.fault_sites_on != 0;
    if (r.ok()) continue;
    opt.record = true;
    engine->reset(opt);
    r = engine->run();
    // A violation: shrink (safety properties replay in async semantics), write the replay, report.
    std::vector<Step> shown = r.trace;
    if (!no_shrink && r.violation != Violation::liveness) shown = shrink(opt.team, s, r.trace, r.violation, 20000, check);
    const std::string path = replay_dir + "/roleswap-fuzz-" + std::to_string(s) + "-" + to_string(r.violation) + ".replay.json";
    std::ofstream(path) << replay_json(opt.team, s, r.violation, shown, faults, r.trace.size()).dump(1) << "\n";
    std::fprintf(stderr, "violation of %s, seed %llu: %s\nconfiguration:\n%s%zu steps (of %zu recorded):\n%sreplay: %s\n",
                 to_string(r.violation), static_cast<unsigned long long>(s), r.detail.c_str(), faults.describe().c_str(),
                 shown.size(), r.trace.size(), steps_text(opt.team, shown).c_str(), path.c_str());
    violations.push_back({{"property", to_string(r.violation)},
                          {"seed", s},
                          {"replay", path},
                          {"trace_length", shown.size()},
                          {"recorded_length", r.trace.size()},
                          {"detail", r.detail},
                          {"faults", json::parse(faults.to_json())}});
    break;
  }
  const double wall = elapsed();
  json report = {{"variant", variant},
                 {"robots", robots},
                 {"runs", done},
                 {"steps", steps},
                 {"messages", messages},
                 {"seconds", wall},
                 {"steps_per_second", wall > 0 ? static_cast<double>(steps) / wall : 0.0},
                 {"violations", violations},
                 {"coverage", {{"pairs_exercised", coverage_count(coverage)}, {"pairs_total", kCoveragePairs}}},
                 {"swaps",
                  {{"attempted", swaps.attempted},
                   {"committed", swaps.committed},
                   {"aborted", swaps.aborted},
                   {"rolled_back", swaps.rolled_back},
                   {"roleless_robot_seconds", swaps.roleless_robot_seconds}}},
                 {"seed", seed},
                 {"swarm", swarm},
                 {"liveness", liveness},
                 {"pct_depth", pct}};
  if (liveness) report["liveness_bound_us"] = bound;
  json who = json::array(), checked = json::array();
  for (int r = 0; r < 16; ++r)
    if ((initiators >> r) & 1u && (initiators != 0xFFFF || r < robots)) who.push_back(r);
  for (Violation v : {Violation::S1, Violation::S2, Violation::S3, Violation::liveness})
    if ((check >> static_cast<unsigned>(v)) & 1u) checked.push_back(to_string(v));
  report["initiators"] = who;
  report["initiate_mean_ms"] = initiate_ms;
  report["check"] = checked;
  report["protocol_timing"] = {{"max_resends", team.timing.max_resends},
                               {"lock_retries", team.timing.lock_retries},
                               {"auto_repair", team.timing.auto_repair}};
  if (fault_points > 0) {
    json sites = json::object();
    for (std::uint8_t k = 0; k < kFaultSiteCount; ++k) sites[to_string(static_cast<FaultSite>(k))] = point_hits[k];
    report["fault_points"] = {{"share", fault_points}, {"runs_with_sites_on", runs_with_points}, {"hits", sites}};
  }
  if (!swarm) report["faults"] = json::parse(base.to_json());
  if (json_out == "-") {
    std::cout << report.dump(1) << "\n";
  } else if (!json_out.empty()) {
    std::ofstream out(json_out);
    if (!out) {
      std::fprintf(stderr, "roleswap-fuzz: cannot write %s\n", json_out.c_str());
      return 2;
    }
    out << report.dump(1) << "\n";
  } else {
    std::fprintf(stderr, "%llu runs, %llu steps, %.0f steps/s, %zu violation(s)\n", static_cast<unsigned long long>(done),
                 static_cast<unsigned long long>(steps), wall > 0 ? static_cast<double>(steps) / wall : 0.0, violations.size());
  }
  return violations.empty() ? 0 : 1;
}
