// Running matches for roleswap-sim: one match with the invariant monitor in the loop (stopping at a
// breach when asked, and writing a replay of it), and campaigns of many seeded matches in parallel
// processes with a summary (mean and 95 % interval per metric).
#pragma once

#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "roleswap/sim/hammerheads.hpp"
#include "roleswap/sim/match.hpp"

namespace roleswap::sim::cli {

struct RunSpec {
  MatchConfig config;
  std::string home, away;
  std::shared_ptr<HammerheadsOptions> options;  // the registry's factories read it
  std::string chaos_name = "none";
  std::string record, html;   // single match only
  double frame_hz = 20;
  std::string breach_dir = ".";
  std::string command_line;   // for the breach file, to replay
};

/// Exit codes: 0 ok, 1 runtime failure, 2 bad arguments, 3 an invariant breach stopped a run.
inline constexpr int kExitBreach = 3;

/// Plays one match (seed = spec.config.seed). Returns its report with the team extras; sets
/// `stopped` when the monitor stopped it (a replay was then written to breach_dir).
nlohmann::json run_match(const RunSpec& spec, bool& stopped);

/// Plays `matches` matches with seeds seed, seed+1, ... in up to `jobs` child processes, writes one
/// JSON line per match in seed order and then the summary line. Returns the exit code.
int run_campaign(const RunSpec& spec, int matches, int jobs, std::ostream& out);

/// The summary of match reports: {"summary": {...}} (schema in docs/experiments.md).
nlohmann::json summarise(const std::vector<nlohmann::json>& reports);

/// Half-width factor of a two-sided 95 % Student t interval with n-1 degrees of freedom.
double t95(std::size_t n);

}  // namespace roleswap::sim::cli
