// The driver: one robot on DDS. It owns a roleswap::Node, the DDS entities of the robot and its
// timers, feeds received samples and deadline ticks to the core and publishes what the core
// returns. One thread, blocked on a waitset whose timeout is the earliest of the node's deadline,
// the next chaos-delayed send and the next swap to initiate: no polling loop.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "roleswap/auth.hpp"
#include "roleswap/config.hpp"
#include "roleswap/node.hpp"
#include "roleswap/transport/chaos.hpp"
#include "roleswap/transport/codec.hpp"

namespace roleswap::transport {

struct DriverOptions {
  TeamConfig team{};
  RobotId self = 0;
  std::uint64_t seed = 1;              ///< the node's jitter and the proposals come from it
  std::uint32_t domain_id = 0;
  std::string dds_config;              ///< XML or file (see resolve_config); empty = loopback
  std::vector<std::string> dds_config_add;  ///< fragments added to it (compose_config)
  ChaosOptions chaos{};
  std::uint64_t chaos_seed = 0;
  TimeUs initiate_every_us = 0;        ///< initiate a swap this often (0 = never)
  bool back_to_back = false;           ///< initiate the next swap as soon as the previous one ended
  TimeUs initiate_for_us = kNever;     ///< only initiate during this long after start-up
  std::uint64_t max_swaps = 0;         ///< stop once this many initiated swaps ended (0 = no limit)
  TimeUs run_for_us = kNever;          ///< stop after this long
  TimeUs peer_wait_us = 10'000'000;    ///< start-up: how long to wait for every teammate
  TimeUs settle_us = 100'000;          ///< start-up: grace after every teammate was matched
  std::optional<std::filesystem::path> state_dir;  ///< persist node.durable() here
  bool fsync = false;                  ///< fsync each durable write (survive power loss, not only crashes)
  bool rejoin = false;                 ///< start as a restarted robot (role-less) even without state
  TimeUs position_period_us = 0;       ///< publish Fig. 3 position messages this often (0 = never)
  std::optional<TeamKey> team_key;     ///< HMAC mode (security.hpp): tag every sample, verify every one
  std::function<void(const std::string&)> log;  ///< role changes, swap outcomes; null = silent
};

struct DriverStats {
  // swaps this robot initiated (user swaps; repairs counted apart)
  std::uint64_t attempted = 0, committed = 0, aborted = 0, rolled_back = 0, unsettled = 0;
  std::uint64_t retries = 0, initiate_refused = 0;
  std::uint64_t repairs_started = 0, repairs_committed = 0;
  // messages
  std::uint64_t sent = 0;             ///< messages the core asked to send
  std::uint64_t samples_written = 0;  ///< DDS samples (a broadcast travels as one)
  std::uint64_t write_errors = 0;
  std::uint64_t received = 0;         ///< valid messages handed to the core
  ReasonCounts rejected;              ///< samples refused by the transport, by reason (never seen by the core)
  ReasonCounts refused;               ///< messages the core refused, by reason
  std::uint64_t role_changes = 0, announcements = 0, persists = 0;
  // Liveliness (qos::kLivelinessLease): teammates whose protocol writers stopped being alive
  // while still matched (a crash or hang, not a clean exit), and came back.
  std::uint64_t teammates_lost = 0, teammates_back = 0;
  std::uint16_t lost_mask = 0;        ///< teammates not alive now
  std::uint16_t ever_lost_mask = 0;   ///< teammates seen not alive at some point
  std::vector<TimeUs> latencies_us;   ///< initiate -> every robot holds its new role, as seen here
  TimeUs startup_us = -1;             ///< until every teammate was matched (-1: timed out)
  double cpu_at_ready = 0;            ///< process CPU seconds when start-up ended
  TimeUs ready_at_us = 0, ended_at_us = 0;
};

class Driver {
 public:
  /// Creates the DDS entities and the node (restored from the state directory when it holds a
  /// record). Throws std::runtime_error / dds::Error with a clear message on failure.
  explicit Driver(DriverOptions options);
  ~Driver();
  Driver(const Driver&) = delete;
  Driver& operator=(const Driver&) = delete;

  /// Runs until run_for_us passed or request_stop() was called.
  void run();
  /// Thread-safe (not async-signal-safe: call it from a signal-waiting thread, not a handler).
  void request_stop();

  const Node& node() const;
  const DriverStats& stats() const;
  const ChaosStats& chaos_stats() const;
  /// The JSON report described in docs/transport.md.
  nlohmann::json report() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Median and p99 (nearest rank) of `v`, 0 when empty.
struct Percentiles {
  TimeUs median = 0, p99 = 0, max = 0;
  std::size_t count = 0;
};
Percentiles percentiles(std::vector<TimeUs> v);

/// The monotonic clock the driver runs on, in microseconds.
TimeUs monotonic_us();

/// CPU time (user + system) and peak resident set of this process.
double cpu_seconds();
long max_rss_kb();

}  // namespace roleswap::transport
