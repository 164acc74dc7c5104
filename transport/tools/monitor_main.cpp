// roleswap-monitor: watches a team's role announcements and reports every interval in which two
// robots held the same role.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/monitor.hpp"
#include "roleswap/transport/security.hpp"
#include "roleswap/transport/team.hpp"

using namespace roleswap;
using namespace roleswap::transport;

int main(int argc, char** argv) {
  SignalWaiter::block_signals();
  CLI::App app{"roleswap-monitor: checks that no two robots of a team hold the same role"};
  int team = 1, robots = 4, domain = 0;
  double seconds = 0;
  std::string json_path, dds_config;
  bool quiet = false;
  app.add_option("--team", team, "team id (1..65535)")->check(CLI::Range(1, 65535));
  app.add_option("--robots", robots, "team size (2..16)")->check(CLI::Range(2, 16));
  app.add_option("--domain", domain, "DDS domain id (0..229)")->check(CLI::Range(0, 229));
  app.add_option("--seconds", seconds, "run for S seconds (0: until SIGINT/SIGTERM)")->check(CLI::Range(0.0, 86400.0));
  app.add_option("--json", json_path, "write the JSON report to FILE ('-': stdout)");
  app.add_option("--dds-config", dds_config, "Cyclone DDS XML file (default: built-in loopback configuration)");
  std::vector<std::string> dds_config_add;
  app.add_option("--dds-config-add", dds_config_add, "XML file added to that configuration (repeatable)");
  std::string secure_dir;
  app.add_option("--secure", secure_dir, "DDS Security: team directory made by `roleswap-robot keys` (uses DIR/monitor)");
  app.add_flag("-q,--quiet", quiet, "no log on stderr");
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  MonitorOptions o;
  o.team = paper_team(static_cast<std::uint16_t>(team), static_cast<std::uint8_t>(robots), Variant::hardened, false);
  o.domain_id = static_cast<std::uint32_t>(domain);
  o.dds_config = dds_config;
  o.dds_config_add = dds_config_add;
  try {
    if (!secure_dir.empty()) o.dds_config_add.push_back(security_config(secure_dir, "monitor"));
  } catch (const std::exception& e) {
    return usage_error("roleswap-monitor", e.what());
  }
  o.run_for_us = seconds > 0 ? static_cast<std::int64_t>(seconds * 1e6) : -1;
  const std::string prefix = "[monitor team " + std::to_string(team) + "] ";
  if (!quiet) o.log = [prefix](const std::string& s) { std::fprintf(stderr, "%s%s\n", prefix.c_str(), s.c_str()); };
  try {
    Monitor monitor(o);
    SignalWaiter signals([&monitor] { monitor.request_stop(); });
    monitor.run();
    const auto report = monitor.report();
    if (!quiet) std::fprintf(stderr, "%s%d conflict(s)\n", prefix.c_str(), report["conflicts"].get<int>());
    if (!json_path.empty() && !write_text(json_path, report.dump(2))) {
      std::cerr << "roleswap-monitor: cannot write " << json_path << "\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "roleswap-monitor: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
