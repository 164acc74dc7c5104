// roleswap-check: explores every interleaving of the real protocol code within stated bounds.
// Exit codes: 0 every property holds, 1 a violation was found, 2 bad arguments, 3 incomplete.
#include "roleswap/cli.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "config_file.hpp"
#include "roleswap/model/config_limits.hpp"
#include "roleswap/model/report.hpp"

using namespace roleswap;
using namespace roleswap::model;

namespace {

constexpr int kExitHolds = 0, kExitViolated = 1, kExitBadArgs = 2, kExitIncomplete = 3;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

long parse_int(const std::string& s, const std::string& what) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(s, &used);
  } catch (...) {
    throw std::invalid_argument(what + ": '" + s + "' is not a number");
  }
  if (used != s.size()) throw std::invalid_argument(what + ": '" + s + "' is not a number");
  return v;
}

// Half of the memory this process may use: the machine's, or its cgroup's limit if lower. The
// default --max-memory-mb, so that a run too big for the machine ends "incomplete" instead of
// being killed by the kernel (the bound counts the search's own structures, not all of its RSS).
std::uint64_t default_memory_bound_mb() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  std::uint64_t bytes = pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) : 0;
  if (std::ifstream f("/sys/fs/cgroup/memory.max"); f) {
    std::uint64_t limit = 0;
    if (f >> limit && limit > 0 && (bytes == 0 || limit < bytes)) bytes = limit;  // "max" reads as no number
  }
  return bytes / 2 / (1024 * 1024);
}

bool write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  return static_cast<bool>(out);
}

std::string html_page(const std::string& title, const std::string& body) {
  return "<!doctype html><html><head><meta charset='utf-8'><title>" + html_escape(title) +
         "</title><style>body{font-family:sans-serif} pre{background:#f6f6f6;padding:8px}</style></head><body>\n" + body +
         "</body></html>\n";
}

// An incomplete breadth-first run: what it did check, and how fast the space was still growing.
std::string layer_summary(const SearchResult& res) {
  const auto k = static_cast<std::size_t>(res.checked_depth);
  std::string out = "  bounded check: every execution of up to " + std::to_string(k) + " steps; states per depth:";
  const std::size_t n = res.layers.size();
  for (std::size_t d = 0; d < n; ++d) {
    if (n > 12 && d == 4) {
      out += ", ...";
      d = n - 7;
      continue;
    }
    out += (d ? ", " : " ") + std::to_string(res.layers[d]) + (d > k ? " (so far)" : "");
  }
  if (k >= 1 && k < n && res.layers[k - 1] > 0) {
    char ratio[32];
    std::snprintf(ratio, sizeof ratio, "%.1f", static_cast<double>(res.layers[k]) / static_cast<double>(res.layers[k - 1]));
    out += "; depth " + std::to_string(k) + " has " + ratio + "x depth " + std::to_string(k - 1) + "'s";
  }
  return out + "\n";
}

int run_replay_file(const std::string& path) {
  const json file = load_config_file(path);
  const ReplayOutcome r = run_replay(file);
  const std::string wanted = file.value("property", std::string{});
  std::cout << "replay of " << path << " (" << r.steps << " steps, recorded property " << wanted << ")\n" << r.text;
  bool reproduced = false;
  for (const auto& [p, step] : r.violations) {
    std::cout << "  " << to_string(p) << " violated at step " << step << "\n";
    if (wanted == to_string(p)) reproduced = true;
  }
  if (wanted == "sometimes-commit" || wanted == "sometimes-roles-move")
    std::cout << "  (non-triviality failures have no trace to replay)\n";
  std::cout << (reproduced ? "reproduced: " : "NOT reproduced: ") << wanted << "\n";
  return reproduced ? kExitViolated : kExitHolds;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"roleswap-check: exhaustive interleaving explorer (explicit-state model checker) over the real roleswap protocol code"};
  std::string variant = "hardened", pinned, initiators = "all", timing = "async", search = "bfs";
  std::string json_out, trace_out, config_file, replay_file;
  // Defaults are the library's (Bounds, SearchOptions), so that the CLI and ClusterSpec{} agree.
  const Bounds bound_defaults{};
  const SearchOptions search_defaults{};
  int robots = 4, roles = 0, attempts = bound_defaults.attempts, drops = bound_defaults.drops, dups = bound_defaults.dups,
      crashes = bound_defaults.crashes, partitions = bound_defaults.partitions, capacity = bound_defaults.channel_capacity;
  int max_delay = bound_defaults.max_delay, drift = bound_defaults.drift;
  long long quantum_us = bound_defaults.quantum_us;
  bool fifo = false, symmetry = false, exact = false, no_liveness = false, determinism = false, progress = false, no_step_cache = false;
  bool no_repair = false, stop_at_first = false, compact = false, collect_inert = false;
  int resends = -1, retries = -1, repairs = 0;
  std::string proposals = "all";
  std::string spill_dir;
  std::uint64_t frontier_memory_mb = 1024;
  std::uint64_t max_states = 0, max_memory_mb = 0, seed = search_defaults.seed, walks = search_defaults.walks;
  std::uint32_t walk_length = search_defaults.walk_length, max_depth = 0;
  std::size_t workers = search_defaults.workers;

  app.add_option("--variant", variant, "hardened | paper-resend | paper-rollback")->capture_default_str();
  app.add_option("--robots", robots, "team size N (" + range_text(flag_limit("--robots")) + ")")->capture_default_str();
  app.add_option("--roles", roles, "number of roles M (1..N; default N)");
  std::vector<std::string> pinned_items, initiator_items;
  app.add_option("--pinned", pinned_items, "pins, e.g. 0=0,2=3 (role R only ever held by robot I)")->delimiter(',');
  app.add_option("--initiators", initiator_items, "all | I,J,... (robots that may initiate swaps; default all)")->delimiter(',');
  app.add_option("--attempts", attempts, "swaps each initiator may start")->capture_default_str();
  app.add_option("--drop", drops, "messages the network may lose")->capture_default_str();
  app.add_option("--dup", dups, "messages the network may duplicate")->capture_default_str();
  app.add_option("--crash", crashes, "crash-restarts")->capture_default_str();
  app.add_option("--partitions", partitions, "isolations (every message to/from one robot lost at once)")->capture_default_str();
  app.add_flag("--fifo", fifo, "per-link FIFO delivery");
  app.add_option("--timing", timing, "async | ordered-timers | bounded")->capture_default_str();
  app.add_option("--search", search, "bfs | dfs | random")->capture_default_str();
  app.add_flag("--symmetry", symmetry, "reduce by permutations of unpinned roles");
  app.add_flag("--collect-inert", collect_inert,
               "safety-only reduction (hardened variant): deliver at once every message its receiver ignores forever; "
               "liveness is not checked");
  app.add_option("--max-states", max_states, "stop (incomplete) after this many states; 0 = no bound");
  app.add_option("--max-depth", max_depth,
                 "bfs: check the states up to this many steps from the initial one and expand no deeper (incomplete "
                 "if deeper states exist: a bounded check of every execution of that length); 0 = no bound");
  app.add_option("--max-memory-mb", max_memory_mb,
                 "stop (incomplete) beyond this much search memory; 0 = no bound (default: half the machine's memory)");
  app.add_option("--spill-dir", spill_dir,
                 "bfs: keep the frontier beyond --frontier-memory-mb in an unlinked file in DIR (as TLC does; the "
                 "frontier is most of a big search's memory)");
  app.add_option("--frontier-memory-mb", frontier_memory_mb, "bfs with --spill-dir: frontier kept in memory (at least 8)")
      ->capture_default_str();
  app.add_option("--json", json_out, "write the JSON report to FILE, or - for stdout");
  app.add_option("--trace-out", trace_out, "write traces to FILE (text), FILE.html (sequence charts), FILE.<property>.replay.json");
  app.add_option("--config", config_file, "team and bounds from a JSON or TOML (*.toml) file (fields as in the report's config); flags given too override it");
  app.add_option("--replay", replay_file, "re-execute a replay file and report the violation it shows");
  app.add_flag("--exact", exact, "store whole states instead of fingerprints");
  app.add_flag("--no-liveness", no_liveness, "skip L1/L2 (saves the graph's memory)");
  app.add_flag("--check-determinism", determinism, "re-execute every transition and compare");
  app.add_option("--workers", workers,
                 "threads expanding breadth-first states in parallel (1..256; the result is the same for any number)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}))
      ->capture_default_str();
  app.add_flag("--no-step-cache", no_step_cache, "take every step on the full path (no cache of local steps; same result, slower)");
  app.add_option("--seed", seed, "seed of --search random")->capture_default_str();
  app.add_option("--walks", walks, "random walks")->capture_default_str();
  app.add_option("--walk-length", walk_length, "steps per random walk")->capture_default_str();
  app.add_option("--channel-capacity", capacity, "messages in flight per directed link (a step that would exceed it waits)")->capture_default_str();
  app.add_option("--quantum-us", quantum_us, "bounded timing: one time step")->capture_default_str();
  app.add_option("--max-delay", max_delay, "bounded timing: quanta a message may be in flight")->capture_default_str();
  app.add_option("--drift", drift, "bounded timing: quanta a robot's clock may run ahead")->capture_default_str();
  app.add_option("--resends", resends, "protocol timing: max_resends of SWAP/outcome (default: the core's 3)");
  app.add_option("--retries", retries, "protocol timing: lock_retries after an aborted lock phase (default: the core's 2)");
  app.add_option("--repairs", repairs,
                 "hardened: repair attempts a role-less robot makes before it waits for a swap (the core's max_repairs; "
                 "default 0 = no limit)");
  app.add_option("--proposals", proposals, "all (every valid assignment) | changing (all but the initial one)")->capture_default_str();
  app.add_flag("--no-repair", no_repair, "hardened: switch off automatic repair of a missing role");
  app.add_flag("--progress", progress, "a progress line on stderr every second");
  app.add_flag("--stop-at-first", stop_at_first, "end at the first safety violation (with BFS, a shortest trace)");
  app.add_flag("--compact", compact,
               "compaction mode: 8-byte fingerprints only (no parent log, no liveness); traces are rebuilt by a second search");

  if (const auto stop = cli::parse_command_line(app, argc, argv)) return *stop;
  for (const auto& item : pinned_items) pinned += (pinned.empty() ? "" : ",") + item;
  if (!initiator_items.empty()) {
    initiators.clear();
    for (const auto& item : initiator_items) initiators += (initiators.empty() ? "" : ",") + item;
  }

  if (!replay_file.empty()) {
    try {
      return run_replay_file(replay_file);
    } catch (const std::exception& e) {
      std::cerr << "roleswap-check: " << e.what() << "\n";
      return kExitBadArgs;
    }
  }

  ClusterSpec spec;
  SearchOptions opt;
  try {
    auto given = [&](const char* name) { return app.count(name) > 0; };
    if (!config_file.empty()) spec = spec_from_json(load_config_file(config_file));
    TeamConfig& t = spec.team;
    Bounds& b = spec.bounds;
    if (given("--variant") || config_file.empty()) t.variant = variant_from(variant);
    if (given("--robots") || config_file.empty()) {
      t.robots = flag_value<std::uint8_t>(robots, flag_limit("--robots"));
      t.roles = t.robots;
      t.initial = TeamConfig::identity_assignment(t.roles);
      t.pinned_robot = TeamConfig::filled(kNoRobot);
    }
    if (given("--roles")) {
      t.roles = flag_value<std::uint8_t>(roles, roles_limit(t.robots));
      t.initial = TeamConfig::identity_assignment(t.roles);
    }
    if (given("--pinned")) {
      t.pinned_robot = TeamConfig::filled(kNoRobot);
      for (const std::string& item : split(pinned, ',')) {
        const auto eq = item.find('=');
        if (eq == std::string::npos) throw std::invalid_argument("--pinned: expected R=I, got '" + item + "'");
        const long role = check_range(parse_int(item.substr(0, eq), "--pinned"), 0, t.roles - 1, "--pinned role");
        const long robot = check_range(parse_int(item.substr(eq + 1), "--pinned"), 0, t.robots - 1, "--pinned robot");
        t.pinned_robot[static_cast<std::size_t>(role)] = static_cast<RobotId>(robot);
      }
      // Start from an assignment that respects the pins: each pinned role with its robot.
      Assignment a;
      std::vector<bool> used(t.roles, false);
      for (RoleId role = 0; role < t.roles; ++role)
        if (t.pinned_robot[role] != kNoRobot) {
          if (a[t.pinned_robot[role]] != kNoRole) throw std::invalid_argument("--pinned: a robot pinned to two roles");
          a[t.pinned_robot[role]] = role;
          used[role] = true;
        }
      RoleId next = 0;
      for (RobotId r = 0; r < t.robots; ++r) {
        if (a[r] != kNoRole) continue;
        while (next < t.roles && used[next]) ++next;
        if (next < t.roles) {
          a[r] = next;
          used[next] = true;
        }
      }
      t.initial = a;
    }
    if (given("--initiators") || config_file.empty()) {
      if (initiators == "all") {
        b.initiators = (1u << t.robots) - 1u;
      } else {
        b.initiators = 0;
        for (const std::string& item : split(initiators, ','))
          b.initiators |= 1u << check_range(parse_int(item, "--initiators"), 0, t.robots - 1, "--initiators");
        if (b.initiators == 0) throw std::invalid_argument("--initiators: empty list");
      }
    }
    if (given("--attempts") || config_file.empty()) b.attempts = flag_value<std::uint8_t>(attempts, flag_limit("--attempts"));
    if (given("--drop") || config_file.empty()) b.drops = flag_value<std::uint8_t>(drops, flag_limit("--drop"));
    if (given("--dup") || config_file.empty()) b.dups = flag_value<std::uint8_t>(dups, flag_limit("--dup"));
    if (given("--crash") || config_file.empty()) b.crashes = flag_value<std::uint8_t>(crashes, flag_limit("--crash"));
    if (given("--partitions") || config_file.empty())
      b.partitions = flag_value<std::uint8_t>(partitions, flag_limit("--partitions"));
    if (given("--fifo")) b.fifo = fifo;
    if (given("--timing") || config_file.empty()) b.timing = timing_from(timing);
    if (given("--channel-capacity") || config_file.empty())
      b.channel_capacity = flag_value<std::uint8_t>(capacity, flag_limit("--channel-capacity"));
    if (given("--quantum-us")) b.quantum_us = flag_value<TimeUs>(quantum_us, flag_limit("--quantum-us"));
    if (given("--max-delay")) b.max_delay = flag_value<std::uint8_t>(max_delay, flag_limit("--max-delay"));
    if (given("--drift")) b.drift = flag_value<std::uint8_t>(drift, flag_limit("--drift"));
    if (given("--no-repair")) t.timing.auto_repair = false;
    if (given("--resends")) t.timing.max_resends = flag_value<std::uint8_t>(resends, flag_limit("--resends"));
    if (given("--retries")) t.timing.lock_retries = flag_value<std::uint8_t>(retries, flag_limit("--retries"));
    if (given("--repairs")) t.timing.max_repairs = flag_value<std::uint8_t>(repairs, flag_limit("--repairs"));
    if (given("--proposals")) {
      if (proposals == "all") {
        spec.proposals.clear();
      } else if (proposals == "changing") {
        spec.proposals.clear();
        for (const Assignment& a : all_assignments(t))
          if (a != t.initial) spec.proposals.push_back(a);
      } else {
        throw std::invalid_argument("unknown --proposals '" + proposals + "' (all, changing)");
      }
    }
    if (given("--symmetry")) spec.symmetry = symmetry;
    spec.collect_inert = collect_inert;
    if (spec.symmetry && t.variant == Variant::hardened && b.crashes > 0 && t.timing.auto_repair)
      throw std::invalid_argument("--symmetry is unsound for the hardened variant with crashes: its repair plan hands "
                                  "free roles out in id order, so roles are not interchangeable");
    if (search == "bfs") opt.search = SearchKind::bfs;
    else if (search == "dfs") opt.search = SearchKind::dfs;
    else if (search == "random") opt.search = SearchKind::random;
    else throw std::invalid_argument("unknown --search '" + search + "' (bfs, dfs, random)");
    opt.exact = exact;
    opt.liveness = !no_liveness;
    opt.check_determinism = determinism;
    opt.max_states = max_states;
    opt.max_depth = max_depth;
    if (!spill_dir.empty()) {
      if (opt.search != SearchKind::bfs) throw std::invalid_argument("--spill-dir applies to --search bfs only");
      std::error_code ec;
      if (!std::filesystem::is_directory(spill_dir, ec))
        throw std::invalid_argument("--spill-dir '" + spill_dir + "' is not a directory");
      opt.spill_dir = spill_dir;
    } else if (given("--frontier-memory-mb")) {
      throw std::invalid_argument("--frontier-memory-mb needs --spill-dir");
    }
    if (frontier_memory_mb < 8 || frontier_memory_mb > (1u << 20))
      throw std::invalid_argument("--frontier-memory-mb must be 8..1048576");
    opt.frontier_memory_bytes = frontier_memory_mb << 20;
    if (max_depth && opt.search != SearchKind::bfs)
      throw std::invalid_argument("--max-depth applies to --search bfs only (a depth-first search reaches a state first by any path)");
    if (!given("--max-memory-mb")) max_memory_mb = default_memory_bound_mb();
    opt.max_memory_bytes = max_memory_mb * 1024ull * 1024ull;
    opt.seed = seed;
    opt.walks = walks;
    opt.walk_length = walk_length;
    opt.progress = progress;
    opt.stop_at_first = stop_at_first;
    opt.compact = compact;
    opt.step_cache = !no_step_cache;
    opt.workers = workers;
    if (workers > 1 && opt.search != SearchKind::bfs)
      throw std::invalid_argument("--workers applies to --search bfs only (depth-first and random search run on one thread)");
    if (compact && exact) throw std::invalid_argument("--compact and --exact exclude each other");
    const std::string err = check_spec(spec);
    if (!err.empty()) throw std::invalid_argument(err);
  } catch (const std::exception& e) {
    std::cerr << "roleswap-check: " << e.what() << "\n";
    return kExitBadArgs;
  }

  const Cluster<Node> cluster(spec);
  Checker<Node> checker(cluster, opt);
  SearchResult res;
  try {
    res = checker.run();
  } catch (const std::exception& e) {  // the spill file could not be created or read back, say
    std::cerr << "roleswap-check: " << e.what() << "\n";
    return kExitBadArgs;
  }

  // ---- report ----
  const TeamConfig& t = spec.team;
  const Bounds& b = spec.bounds;
  std::ostringstream human;
  human << "roleswap-check  variant " << to_string(t.variant) << "  robots " << int{t.robots} << "  roles " << int{t.roles}
        << "  timing " << to_string(b.timing) << "  search " << to_string(opt.search)
        << (opt.workers > 1 ? "  workers " + std::to_string(opt.workers) : std::string()) << (spec.symmetry ? " +symmetry" : "")
        << (spec.collect_inert ? " +collect-inert" : "")
        << (opt.exact ? " exact" : " fingerprints") << "\n  bounds: attempts " << int{b.attempts} << "  drop " << int{b.drops}
        << "  dup " << int{b.dups} << "  crash " << int{b.crashes} << "  partitions " << int{b.partitions}
        << (b.fifo ? "  fifo" : "") << "  channel capacity " << int{b.channel_capacity} << "  proposals " << cluster.proposals().size()
        << "\n";
  char line[512];
  std::snprintf(line, sizeof line,
                "  %llu states, %llu transitions, depth %llu, %.2f s (CPU %.2f s), %.0f states/s (%.0f per CPU-second), "
                "%.1f bytes/state (visited set) + %.0f (parent log), peak RSS %.1f MB, collision probability %.2g%s\n",
                static_cast<unsigned long long>(res.states), static_cast<unsigned long long>(res.transitions),
                static_cast<unsigned long long>(res.depth), res.seconds, res.cpu_seconds, res.states_per_second,
                res.states_per_cpu_second, res.bytes_per_state, res.trace_bytes_per_state,
                static_cast<double>(res.peak_memory_bytes) / 1e6, res.collision_probability,
                res.complete ? "" : ("  [" + res.stop_reason + "]").c_str());
  human << line;
  if (res.depth_saturated) human << "  depth: some states lie deeper than " << res.depth << " (the frontier counts no further)\n";
  if (!res.complete && res.checked_depth >= 0) human << layer_summary(res);
  if (res.peak_spilled_bytes || !res.spill_error.empty())
    human << "  frontier: at most " << res.peak_frontier / 1000000 << " MB in memory, " << res.peak_spilled_bytes / 1000000
          << " MB in the spill file" << (res.spill_error.empty() ? std::string() : "; " + res.spill_error) << "\n";
  if (res.blocked) human << "  " << res.blocked << " steps waited on a full link (channel capacity bound)\n";
  if (res.trace_rebuild_states)
    human << "  traces rebuilt by a second search over " << res.trace_rebuild_states << " states in " << res.trace_rebuild_seconds
          << " s\n";

  json report = spec_json(spec);
  report.erase("proposals");
  report["proposals"] = cluster.proposals().size();
  report["search"] = to_string(opt.search);
  report["workers"] = opt.workers;
  report["exact"] = opt.exact;
  report["collect_inert"] = spec.collect_inert;
  report["max_states"] = opt.max_states;
  report["max_depth"] = opt.max_depth;
  report["max_memory_mb"] = opt.max_memory_bytes / (1024ull * 1024ull);
  report["verdict"] = to_string(res.verdict);
  report["complete"] = res.complete;
  report["states"] = res.states;
  report["transitions"] = res.transitions;
  report["blocked_steps"] = res.blocked;
  report["depth"] = res.depth;
  if (res.depth_saturated) report["depth_saturated"] = true;
  if (res.checked_depth >= 0) {
    report["checked_depth"] = res.checked_depth;
    report["layers"] = res.layers;
  }
  report["seconds"] = res.seconds;
  report["states_per_second"] = res.states_per_second;
  report["cpu_seconds"] = res.cpu_seconds;
  report["states_per_cpu_second"] = res.states_per_cpu_second;
  report["compact"] = opt.compact;
  report["stop_at_first"] = opt.stop_at_first;
  report["peak_frontier_bytes"] = res.peak_frontier;
  if (!opt.spill_dir.empty()) {
    report["spill_dir"] = opt.spill_dir;
    report["frontier_memory_mb"] = opt.frontier_memory_bytes >> 20;
    report["peak_spilled_bytes"] = res.peak_spilled_bytes;
    if (!res.spill_error.empty()) report["spill_error"] = res.spill_error;
  }
  report["cached_steps"] = res.cached_steps;
  report["step_cache_misses"] = res.step_cache_misses;
  if (res.trace_rebuild_states) {
    report["trace_rebuild_states"] = res.trace_rebuild_states;
    report["trace_rebuild_seconds"] = res.trace_rebuild_seconds;
  }
  report["bytes_per_state"] = res.bytes_per_state;
  report["trace_bytes_per_state"] = res.trace_bytes_per_state;
  report["peak_memory_bytes"] = res.peak_memory_bytes;
  report["collision_probability"] = res.collision_probability;
  if (!res.stop_reason.empty()) report["stop_reason"] = res.stop_reason;
  json props = json::object();
  json violations = json::array();
  std::string text_traces, html_body;
  for (const PropertyOutcome& o : res.properties) {
    props[to_string(o.property)] = to_string(o.verdict);
    std::snprintf(line, sizeof line, "  %-22s %-10s %s\n", to_string(o.property), to_string(o.verdict), o.note.c_str());
    human << line;
    if (o.verdict != Verdict::violated) continue;
    json v = {{"property", to_string(o.property)}, {"description", describe(o.property)}, {"note", o.note}};
    if (o.witness) {
      const auto trace = make_trace(cluster, *o.witness);
      // With --collect-inert the trace also delivers the collected messages, as steps of their own.
      const std::size_t steps = trace.run.actions.size(), inert = steps - o.witness->steps.size();
      v["trace_length"] = steps;
      if (inert) v["inert_deliveries"] = inert;
      v["trace"] = trace_json(cluster, trace);
      if (o.witness->cycle_start != SIZE_MAX) v["cycle_start"] = o.witness->cycle_start;
      const std::string title = std::string(to_string(o.property)) + " violated (" + describe(o.property) + "): " +
                                std::to_string(steps) + " steps" +
                                (inert ? " (" + std::to_string(inert) + " of them deliver messages collected as inert)" : "");
      const std::string text = trace_text(cluster, trace);
      text_traces += "== " + title + "\n" + text + "\n";
      html_body += "<h2>" + html_escape(title) + "</h2>\n" + msc_svg(cluster, trace, title) + "<pre>" + html_escape(text) + "</pre>\n";
      if (!trace_out.empty()) {
        const std::string rp = trace_out + "." + to_string(o.property) + ".replay.json";
        if (write_file(rp, replay_json(cluster, trace, o.property).dump(1) + "\n")) v["replay"] = rp;
      }
    } else {
      v["trace_length"] = 0;
      v["trace"] = json::array();
    }
    violations.push_back(v);
  }
  report["properties"] = props;
  report["violations"] = violations;
  if (!text_traces.empty()) human << "\n" << text_traces;
  if (!trace_out.empty()) {
    if (!write_file(trace_out, text_traces.empty() ? "no violation\n" : text_traces) ||
        !write_file(trace_out + ".html", html_page("roleswap-check traces", html_body.empty() ? "<p>no violation</p>" : html_body))) {
      std::cerr << "roleswap-check: cannot write '" << trace_out << "'\n";
      return kExitBadArgs;
    }
  }
  human << "verdict: " << to_string(res.verdict) << "\n";
  if (json_out == "-") {
    std::cerr << human.str();
    std::cout << report.dump(2) << "\n";
  } else {
    std::cout << human.str();
    if (!json_out.empty() && !write_file(json_out, report.dump(2) + "\n")) {
      std::cerr << "roleswap-check: cannot write '" << json_out << "'\n";
      return kExitBadArgs;
    }
  }
  switch (res.verdict) {
    case Verdict::holds: return kExitHolds;
    case Verdict::violated: return kExitViolated;
    default: return kExitIncomplete;
  }
}
