// The command-line conventions every roleswap program follows, in one place: --help prints usage
// and exits 0; a bad argument prints what is wrong and exits 2 (each tool's "bad arguments" code).
#pragma once

#include <CLI/CLI.hpp>

#include <iostream>
#include <optional>
#include <string>

namespace roleswap::cli {

inline constexpr int kExitBadArguments = 2;

/// Parses `argc/argv` into `app`. Returns the exit code when the program must stop now (0 after
/// --help, 2 after a parse or validation error, whose message CLI11 has printed), nullopt to go on.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadArguments;
  }
  return std::nullopt;
}

/// Prints "PROGRAM: MESSAGE" and the --help hint on stderr; returns 2 (the exit code of bad arguments).
inline int usage_error(const std::string& program, const std::string& message) {
  std::cerr << program << ": " << message << "\nRun with --help for more information.\n";
  return kExitBadArguments;
}

}  // namespace roleswap::cli
