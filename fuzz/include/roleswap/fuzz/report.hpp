// Replay files (the explorer's roleswap-replay/1 shape, with a "fuzz" section) and readable steps.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "roleswap/fuzz/engine.hpp"

namespace roleswap::fuzz {

/// What a replay file holds.
struct ReplayFile {
  TeamConfig team{};
  std::uint64_t seed = 0;            ///< the run's seed (node seeds derive from it)
  Violation property = Violation::none;
  std::vector<Step> steps;
  nlohmann::json fuzz;               ///< the fuzz section as read (faults, trace_length, ...)
};

/// The replay file: format roleswap-replay/1, property, config (the explorer's spec keys, async
/// timing, budgets counted from the steps), steps by content, and a "fuzz" section.
nlohmann::json replay_json(const TeamConfig& team, std::uint64_t seed, Violation property, const std::vector<Step>& steps,
                           const FaultConfig& faults, std::size_t original_length);
/// Parses a replay file; throws std::invalid_argument with a reason on anything malformed.
ReplayFile parse_replay(const nlohmann::json& j);
/// One numbered line per step.
std::string steps_text(const TeamConfig& team, const std::vector<Step>& steps);
std::string message_text(const Message& m, std::uint8_t robots);

}  // namespace roleswap::fuzz
