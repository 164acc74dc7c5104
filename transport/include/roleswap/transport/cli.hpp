// Small helpers shared by the command-line programs.
#pragma once

#include <CLI/CLI.hpp>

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

/// Parses a program's command line the same way everywhere: --help prints and exits 0, a parse
/// error prints CLI11's message and exits 2. Returns the exit code when the program must stop now,
/// nullopt when it should go on.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  return std::nullopt;
}

/// Prints "PROGRAM: MESSAGE" and the --help hint on stderr; returns 2 (the exit code of bad arguments).
inline int usage_error(const std::string& program, const std::string& message) {
  std::cerr << program << ": " << message << "\nRun with --help for more information.\n";
  return 2;
}

}  // namespace roleswap::transport
