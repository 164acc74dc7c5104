// Small helpers shared by the command-line programs.
#pragma once

#include <CLI/CLI.hpp>

#include "roleswap/cli.hpp"

#include <atomic>
#include <csignal>
#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "roleswap/config.hpp"
#include "roleswap/types.hpp"

namespace roleswap::transport {

/// Parses "LO..HI" or "N" (milliseconds, 0..60000) into microseconds; nullopt when malformed.
std::optional<std::pair<TimeUs, TimeUs>> parse_delay_range(const std::string& text);
/// Parses a variant name as printed by to_string(Variant).
std::optional<Variant> parse_variant(const std::string& text);

/// Blocks SIGINT and SIGTERM in every thread (call it first in main, before DDS starts threads) and
/// runs `on_signal` on a dedicated thread when one arrives: the safe way to wake a waitset.
class SignalWaiter {
 public:
  explicit SignalWaiter(std::function<void()> on_signal);
  ~SignalWaiter();
  SignalWaiter(const SignalWaiter&) = delete;
  SignalWaiter& operator=(const SignalWaiter&) = delete;
  /// Blocks the signals in the calling thread (and in threads it creates later).
  static void block_signals();
  int received() const { return received_.load(); }

 private:
  std::thread thread_;
  std::atomic<int> received_{0};
  std::atomic<bool> done_{false};
};

/// Writes `text` to `path` ("-" = stdout); returns false on failure.
bool write_text(const std::string& path, const std::string& text);

// The shared conventions (roleswap/cli.hpp), under the names the transport's programs use.
using cli::parse_command_line;
using cli::usage_error;

}  // namespace roleswap::transport
