// A team network with faults: every message copy is routed through roleswap::fuzz::FaultyNetwork
// (the one fault model, shared with the fuzzer and the DDS decorator) in simulation time. Loss,
// bursty loss, latency with tails, duplication, reordering and partitions all come from it; the
// bus only holds the copies until their arrival time. Deterministic per seed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "roleswap/fuzz/fault_model.hpp"
#include "roleswap/sim/controller.hpp"

namespace roleswap::sim {

/// The --chaos presets (exact parameters in docs/experiments.md and chaos_config()).
enum class ChaosPreset : std::uint8_t { none = 0, lossy = 1, hostile = 2 };
const char* to_string(ChaosPreset p);
std::optional<ChaosPreset> parse_chaos(std::string_view name);

/// The fault configuration of a preset for a team of `robots`.
fuzz::FaultConfig chaos_config(ChaosPreset preset, int robots);

/// Overrides of a preset from the command line: --loss P and --delay-ms LO..HI.
struct ChaosOverrides {
  std::optional<double> loss;  ///< independent loss probability, [0, 1]
  std::optional<std::pair<double, double>> delay_ms;  ///< latency uniform in [lo, hi] ms (reordering on)
};
/// Applies the overrides; throws std::invalid_argument naming the problem when out of range.
fuzz::FaultConfig apply_overrides(fuzz::FaultConfig cfg, const ChaosOverrides& o);
/// Parses "LO..HI" (milliseconds, 0 <= LO <= HI <= 10000); nullopt when malformed.
std::optional<std::pair<double, double>> parse_delay_range(std::string_view text);

class ChaosBus final : public MessageBus {
 public:
  /// Throws std::invalid_argument when the configuration is out of range or its team size differs.
  ChaosBus(int team_size, const fuzz::FaultConfig& config, std::uint64_t seed);
  void send(const Message& message, TimeUs now) override;
  void receive(RobotId robot, TimeUs now, std::vector<Message>& inbox) override;
  BusCounters counters() const override { return counters_; }

  const fuzz::FaultyNetwork& network() const { return net_; }
  /// A hash of every delivery so far (arrival time, addressee, sender, topic, payload): equal
  /// digests mean equal network behaviour (determinism tests).
  std::uint64_t digest() const { return digest_; }

 private:
  struct Pending {
    TimeUs arrival = 0;
    std::uint64_t order = 0;  // ties broken by send order
    Message message;
  };
  int team_size_;
  fuzz::FaultyNetwork net_;
  std::vector<std::vector<Pending>> pending_;  // per addressee, a min-heap on (arrival, order)
  std::uint64_t next_order_ = 0;
  std::uint64_t digest_ = 0x9E3779B97F4A7C15ull;
  BusCounters counters_;
};

}  // namespace roleswap::sim
