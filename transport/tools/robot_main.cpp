// roleswap-robot: one robot of a team as a process, on Cyclone DDS (loopback by default).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/driver.hpp"
#include "roleswap/transport/keys.hpp"
#include "roleswap/transport/security.hpp"
#include "roleswap/transport/team.hpp"

using namespace roleswap;
using namespace roleswap::transport;

int main(int argc, char** argv) {
  // `roleswap-robot keys ...`: make a team's credentials (no DDS involved).
  if (argc >= 2 && std::string(argv[1]) == "keys") return keys_main(argc - 1, argv + 1);
  SignalWaiter::block_signals();  // before DDS creates its threads

  CLI::App app{"roleswap-robot: one robot running the role-swap protocol over Cyclone DDS\n"
               "(roleswap-robot keys --help: make a team's credentials)"};
  int team = 1, id = -1, robots = 4, domain = 0;
  std::string variant_name = "hardened", delay = "0", json_path, state_dir, dds_config;
  double initiate_every_ms = 0, seconds = 0, loss = 0, duplicate = 0, reorder = 0;
  double ack_timeout_ms = 100, lock_timeout_ms = 500, wait_peers_ms = 10000, position_hz = 0;
  std::uint64_t seed = 0, chaos_seed = 0, max_swaps = 0;
  double initiate_for_s = 0;
  int lock_retries = 2;
  std::string backoff = "50..250";
  bool unpin = false, back_to_back = false, quiet = false, fsync = false, rejoin = false;
  app.add_option("--team", team, "team id (1..65535)")->check(CLI::Range(1, 65535));
  app.add_option("--id", id, "this robot's id (0..robots-1)")->required()->check(CLI::Range(0, 15));
  app.add_option("--robots", robots, "team size (2..16)")->check(CLI::Range(2, 16));
  app.add_option("--variant", variant_name, "hardened | paper-resend | paper-rollback");
  app.add_option("--domain", domain, "DDS domain id (0..229)")->check(CLI::Range(0, 229));
  app.add_option("--initiate-every", initiate_every_ms, "initiate a swap every MS milliseconds (0: never)")
      ->check(CLI::Range(0.0, 3.6e6));
  app.add_option("--initiate-for", initiate_for_s, "only initiate during the first S seconds after start-up")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_option("--max-swaps", max_swaps, "exit once this many initiated swaps ended (0: no limit)");
  app.add_flag("--back-to-back", back_to_back, "initiate the next swap as soon as the previous one ended");
  app.add_option("--loss", loss, "chaos: probability of dropping an outgoing message")->check(CLI::Range(0.0, 1.0));
  app.add_option("--duplicate", duplicate, "chaos: probability of duplicating one")->check(CLI::Range(0.0, 1.0));
  app.add_option("--reorder", reorder, "chaos: probability of holding one back past later ones")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--delay-ms", delay, "chaos: delay every outgoing message by LO..HI ms (or N)");
  app.add_option("--seconds", seconds, "run for S seconds (0: until SIGINT/SIGTERM)")->check(CLI::Range(0.0, 86400.0));
  app.add_option("--json", json_path, "write the JSON report to FILE ('-': stdout)");
  app.add_option("--seed", seed, "seed of the node's jitter and the proposals (0: derived from team and id)");
  app.add_option("--chaos-seed", chaos_seed, "seed of the chaos decorator (0: derived from the seed)");
  app.add_flag("--unpin-goalie", unpin, "let role 0 (goalie) move; by default it stays with robot 0");
  app.add_option("--state-dir", state_dir, "persist the durable state here (needed to restart a hardened robot)");
  app.add_flag("--fsync", fsync, "fsync every durable write (survives power loss, slower)");
  app.add_flag("--rejoin", rejoin, "start as a restarted robot (role-less) even without a state file");
  app.add_option("--ack-timeout-ms", ack_timeout_ms, "protocol: acknowledgement timeout")->check(CLI::Range(1.0, 60000.0));
  app.add_option("--lock-timeout-ms", lock_timeout_ms, "protocol: lock timeout")->check(CLI::Range(2.0, 120000.0));
  app.add_option("--lock-retries", lock_retries, "protocol: retries of an aborted lock phase")
      ->check(CLI::Range(0, 255));
  app.add_option("--backoff-ms", backoff, "protocol: back-off before a retry, LO..HI ms");
  app.add_option("--wait-peers-ms", wait_peers_ms, "start-up: wait this long for every teammate")
      ->check(CLI::Range(0.0, 600000.0));
  app.add_option("--position-hz", position_hz, "publish position messages (Fig. 3) at this rate")
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--dds-config", dds_config, "Cyclone DDS XML file (default: built-in loopback configuration)");
  std::vector<std::string> dds_config_add;
  app.add_option("--dds-config-add", dds_config_add, "XML file added to that configuration (repeatable)");
  std::string secure_dir, team_key_path;
  app.add_option("--secure", secure_dir,
                 "DDS Security: team directory made by `roleswap-robot keys` (uses DIR/robot<ID>)");
  app.add_option("--team-key", team_key_path, "HMAC mode: tag and verify every protocol sample with this 32-byte key");
  app.add_flag("-q,--quiet", quiet, "no log on stderr");
  if (const auto rc = parse_command_line(app, argc, argv)) return *rc;
  const auto usage_error = [](const std::string& msg) { return transport::usage_error("roleswap-robot", msg); };
  const auto variant = parse_variant(variant_name);
  if (!variant) return usage_error("--variant must be hardened, paper-resend or paper-rollback");
  if (id >= robots) return usage_error("--id must be below --robots");
  const auto range = parse_delay_range(delay);
  if (!range) return usage_error("--delay-ms must be N or LO..HI with 0 <= LO <= HI <= 60000");
  if (lock_timeout_ms <= ack_timeout_ms) return usage_error("--lock-timeout-ms must exceed --ack-timeout-ms");
  const auto backoff_range = parse_delay_range(backoff);
  if (!backoff_range) return usage_error("--backoff-ms must be N or LO..HI with 0 <= LO <= HI <= 60000");

  DriverOptions o;
  o.team = paper_team(static_cast<std::uint16_t>(team), static_cast<std::uint8_t>(robots), *variant, !unpin);
  o.team.timing.ack_timeout_us = static_cast<TimeUs>(ack_timeout_ms * 1000);
  o.team.timing.lock_timeout_us = static_cast<TimeUs>(lock_timeout_ms * 1000);
  o.team.timing.lock_retries = static_cast<std::uint8_t>(lock_retries);
  o.team.timing.backoff_min_us = backoff_range->first;
  o.team.timing.backoff_max_us = backoff_range->second;
  o.self = static_cast<RobotId>(id);
  o.seed = seed != 0 ? seed : (0x524F4C4553574150ull ^ (std::uint64_t(team) << 16) ^ std::uint64_t(id));
  o.domain_id = static_cast<std::uint32_t>(domain);
  o.dds_config = dds_config;
  o.dds_config_add = dds_config_add;
  try {
    // Added to the loopback (or --dds-config) configuration, never instead of it.
    if (!secure_dir.empty())
      o.dds_config_add.push_back(security_config(secure_dir, robot_identity(static_cast<RobotId>(id))));
    if (!team_key_path.empty()) o.team_key = load_team_key(team_key_path);
  } catch (const std::exception& e) {
    return usage_error(e.what());
  }
  o.chaos.loss = loss;
  o.chaos.duplicate = duplicate;
  o.chaos.reorder = reorder;
  o.chaos.delay_min_us = range->first;
  o.chaos.delay_max_us = range->second;
  o.chaos_seed = chaos_seed != 0 ? chaos_seed : o.seed * 0x9E3779B97F4A7C15ull + 1;
  o.initiate_every_us = static_cast<TimeUs>(initiate_every_ms * 1000);
  o.back_to_back = back_to_back;
  o.initiate_for_us = initiate_for_s > 0 ? static_cast<TimeUs>(initiate_for_s * 1e6) : kNever;
  o.max_swaps = max_swaps;
  o.run_for_us = seconds > 0 ? static_cast<TimeUs>(seconds * 1e6) : kNever;
  o.peer_wait_us = static_cast<TimeUs>(wait_peers_ms * 1000);
  if (!state_dir.empty()) o.state_dir = state_dir;
  o.fsync = fsync;
  o.rejoin = rejoin;
  o.position_period_us = position_hz > 0 ? static_cast<TimeUs>(1e6 / position_hz) : 0;
  const std::string prefix = "[robot " + std::to_string(id) + " team " + std::to_string(team) + "] ";
  if (!quiet) o.log = [prefix](const std::string& line) { std::fprintf(stderr, "%s%s\n", prefix.c_str(), line.c_str()); };
  if (!quiet)
    std::fprintf(stderr, "%sseed %llu, chaos seed %llu, domain %d\n", prefix.c_str(),
                 static_cast<unsigned long long>(o.seed), static_cast<unsigned long long>(o.chaos_seed), domain);

  try {
    Driver driver(o);
    SignalWaiter signals([&driver] { driver.request_stop(); });
    driver.run();
    if (!json_path.empty() && !write_text(json_path, driver.report().dump(2))) {
      std::cerr << "roleswap-robot: cannot write " << json_path << "\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "roleswap-robot: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
