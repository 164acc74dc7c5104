// roleswap-sim: plays one simulated match and prints (or writes) its JSON report; optionally
// records it for the replay viewer; or plays many seeded matches in parallel processes
// (--matches M --jobs J), one JSON line each and a summary line last.
// Exit codes: 0 ok, 1 runtime failure, 2 bad arguments, 3 an invariant breach stopped a run.
#include "roleswap/cli.hpp"

#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "campaign.hpp"
#include "roleswap/sim/chaos_bus.hpp"
#include "roleswap/sim/hammerheads.hpp"
#include "roleswap/sim/match.hpp"
#include "roleswap/sim/recorder.hpp"
#ifdef ROLESWAP_SIM_DDS
#include "roleswap/sim/dds_bus.hpp"
#include "roleswap/transport/security.hpp"
#endif

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

int bad_argument(const std::string& what) {
  std::cerr << "roleswap-sim: " << what << "\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace roleswap::sim;
  CLI::App app{"roleswap-sim: a simulated RoboCup middle-size match of Cye robots with trailers (ODE)"};
  double seconds = 60;
  std::uint64_t seed = 1;
  std::string home = "basic", away = "chase";
  std::string record, html, json_out = "-";
  int robots = 4;
  double physics_hz = 1000, control_hz = 20, frame_hz = 20;
  int iterations = PhysicsParams{}.quickstep_iterations;
  std::string space = "sap", wheels = "contact";
  bool no_trailer = false, list_teams = false;
  // Chaos matches (docs/experiments.md).
  std::string chaos = "none", variant = "hardened", policy = "case-based", disable, delay_ms, trigger_zone = "paper";
  std::string stop_on_breach = "auto", breach_dir = ".";
  double loss = -1, lock_bound = 20, inject_at = -1;
  int matches = 0, jobs = 1;
  bool dds = false;
  std::uint32_t dds_domain = 0;
  std::string secure_dir;
  app.add_option("--seconds", seconds, "simulated match length in seconds")->check(CLI::Range(0.0, 36000.0));
  app.add_option("--seed", seed, "match seed (every random stream derives from it); --matches uses seed, seed+1, ...");
  app.add_option("--home", home, "home team (see --list-teams)");
  app.add_option("--away", away, "away team (see --list-teams)");
  app.add_option("--record", record, "write the match: FILE.html (viewer with the match) or FILE.json (recording)");
  app.add_option("--html", html, "also write the viewer with the match embedded to this file");
  app.add_option("--json", json_out, "write the JSON report to FILE, or - for stdout");
  app.add_option("--robots", robots, "robots per team")->check(CLI::Range(1, 8));
  app.add_option("--physics-hz", physics_hz, "physics rate")->check(CLI::Range(100.0, 10000.0));
  app.add_option("--control-hz", control_hz, "robots' control rate")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--frame-hz", frame_hz, "recording frame rate")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--iterations", iterations, "QuickStep iterations")->check(CLI::Range(1, 200));
  app.add_option("--space", space, "broad phase: sap, hash or simple")->check(CLI::IsMember({"sap", "hash", "simple"}));
  app.add_option("--wheels", wheels, "wheel model: contact (default) or bodies (hinged wheel bodies, slower)")
      ->check(CLI::IsMember({"contact", "bodies"}));
  app.add_flag("--no-trailer", no_trailer, "robots without trailers");
  app.add_flag("--list-teams", list_teams, "list the known teams and exit");
  app.add_option("--chaos", chaos, "the Hammerheads' network: none, lossy or hostile (docs/experiments.md)")
      ->check(CLI::IsMember({"none", "lossy", "hostile"}));
  app.add_option("--variant", variant, "role-swap protocol: hardened, paper-resend or paper-rollback")
      ->check(CLI::IsMember({"hardened", "paper-resend", "paper-rollback"}));
  app.add_option("--policy", policy, "role assignment policy: case-based, utility, cost or none")
      ->check(CLI::IsMember({"case-based", "utility", "cost", "none"}));
  app.add_option("--trigger-zone", trigger_zone,
                 "where the case-based trigger fires: paper (the upper half of the offensive zone, VII.B) or offensive (all of it)")
      ->check(CLI::IsMember({"paper", "offensive"}));
  app.add_option("--disable", disable,
                 "collaboration to turn off, comma list: avoidance, hierarchy, claiming, goalie-support, offensive-support, all");
  app.add_option("--loss", loss, "independent loss probability, replaces the preset's loss")->check(CLI::Range(0.0, 1.0));
  app.add_option("--delay-ms", delay_ms, "latency uniform in LO..HI ms (e.g. 5..40), replaces the preset's");
  app.add_option("--matches", matches, "play M matches (seeds seed..seed+M-1), one JSON line each, then a summary")
      ->check(CLI::Range(1, 100000));
  app.add_option("--jobs", jobs, "parallel match processes (capped at the core count)")->check(CLI::Range(1, 1024));
  app.add_option("--stop-on-breach", stop_on_breach,
                 "stop a match at the first invariant breach: auto (on for hardened, off for the paper's variants), on, off")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  app.add_option("--breach-dir", breach_dir, "where a stopped run writes breach-seedN.html (replay) and .json");
  app.add_option("--lock-bound", lock_bound, "seconds a robot may stay in one protocol attempt")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--inject-double-role", inject_at, "testing aid: forge a double role at this time (s)")
      ->check(CLI::Range(0.0, 36000.0));
  app.add_flag("--dds", dds,
               "DDS mode: the Hammerheads' protocol messages over real Cyclone DDS on loopback (one participant "
               "per robot, the transport's chaos decorator; needs the transport component); not deterministic");
  app.add_option("--dds-domain", dds_domain, "DDS domain id of the DDS mode")->check(CLI::Range(0, 230));
  app.add_option("--secure", secure_dir,
                 "DDS mode with DDS Security: team directory made by `roleswap-robot keys --team 1` (the "
                 "participants run as DIR/sim), added to the loopback configuration");
  auto options = std::make_shared<HammerheadsOptions>();
  TeamRegistry& registry = TeamRegistry::instance();
  register_hammerheads_teams(registry, options);
  if (const auto stop = roleswap::cli::parse_command_line(app, argc, argv)) return *stop;
  if (list_teams) {
    for (const auto& [name, description] : registry.list()) std::cout << name << "\t" << description << "\n";
    return 0;
  }
  for (const std::string* name : {&home, &away})
    if (!registry.contains(*name)) {
      std::string known;
      for (const auto& [n, d] : registry.list()) known += (known.empty() ? "" : ", ") + n;
      return bad_argument("unknown team '" + *name + "' (known: " + known + ")");
    }
  if (!record.empty() && !ends_with(record, ".html") && !ends_with(record, ".json"))
    return bad_argument("--record needs a .html or .json file name, got '" + record + "'");
  if (matches > 0 && (!record.empty() || !html.empty()))
    return bad_argument("--record and --html record one match; they cannot be combined with --matches");
  if (app.count("--jobs") && matches == 0) return bad_argument("--jobs needs --matches");

  // Fail before a long run, not after it, when an output file cannot be written.
  for (const std::string* path : {&record, &html, &json_out}) {
    if (path->empty() || *path == "-") continue;
    std::ofstream probe(*path, std::ios::app);
    if (!probe) {
      std::cerr << "roleswap-sim: cannot write '" << *path << "'\n";
      return 2;
    }
  }

  try {
    cli::RunSpec spec;
    MatchConfig& config = spec.config;
    config.seconds = seconds;
    config.seed = seed;
    config.world.robots_per_team = robots;
    config.world.physics.step = 1.0 / physics_hz;
    config.world.physics.quickstep_iterations = iterations;
    config.world.robot.with_trailer = !no_trailer;
    config.world.space = space == "hash" ? SpaceKind::hash : space == "simple" ? SpaceKind::simple
                                                                                : SpaceKind::sweep_and_prune;
    config.world.wheels = wheels == "bodies" ? WheelModel::bodies : WheelModel::contact;
    config.control_period = 1.0 / control_hz;

    HammerheadsOptions& o = *options;
    o.variant = *parse_variant(variant);
    o.policy = *parse_policy(policy);
    o.case_trigger_from = trigger_zone == "offensive" ? 0.0 : 0.5;
    try {
      o.features = features_without(disable);
    } catch (const std::invalid_argument& e) {
      return bad_argument(std::string("--disable: ") + e.what());
    }
    ChaosOverrides overrides;
    if (loss >= 0) overrides.loss = loss;
    if (!delay_ms.empty()) {
      overrides.delay_ms = parse_delay_range(delay_ms);
      if (!overrides.delay_ms) return bad_argument("--delay-ms needs LO..HI milliseconds with 0 <= LO <= HI <= 10000, got '" + delay_ms + "'");
    }
    o.chaos = apply_overrides(chaos_config(*parse_chaos(chaos), robots), overrides);
    o.monitor.stop_on_breach = stop_on_breach == "on" || (stop_on_breach == "auto" && o.variant == roleswap::Variant::hardened);
    o.monitor.lock_bound_us = static_cast<roleswap::TimeUs>(lock_bound * 1e6);
    if (inject_at >= 0) o.inject_double_role_at = static_cast<roleswap::TimeUs>(inject_at * 1e6);
    if (!secure_dir.empty() && !dds) return bad_argument("--secure needs --dds");
    if (dds) {
#ifdef ROLESWAP_SIM_DDS
      if (matches > 0) return bad_argument("--dds plays one match (DDS participants are not forked)");
      // The transport's decorator with the preset's numbers: loss (bursts folded in), duplicates,
      // reordering, and latency min .. min + 2 x mean extra.
      const roleswap::fuzz::FaultConfig& fc = *o.chaos;
      roleswap::transport::ChaosOptions co;
      co.loss = fc.bursty ? 1 - (1 - fc.loss) * (1 - fc.p_good_to_bad / (fc.p_good_to_bad + fc.p_bad_to_good) * fc.loss_bad) : fc.loss;
      co.duplicate = fc.dup;
      co.reorder = fc.reorder ? 0.1 : 0.0;
      co.delay_min_us = fc.min_delay_us;
      co.delay_max_us = fc.min_delay_us + 2 * fc.mean_extra_delay_us + fc.jitter_us;
      if (!secure_dir.empty()) {
        try {  // every credential present, before anything starts
          (void)roleswap::transport::security_config(secure_dir, roleswap::transport::kSimIdentity);
        } catch (const std::exception& e) {
          return bad_argument(std::string("--secure: ") + e.what());
        }
      }
      o.wrap_bus = [co, dds_domain, secure_dir](const roleswap::TeamConfig& cfg, std::unique_ptr<MessageBus> inner,
                                                std::uint64_t team_seed) -> std::unique_ptr<MessageBus> {
        return std::make_unique<DdsBus>(cfg, std::move(inner), co, team_seed, dds_domain, secure_dir);
      };
#else
      return bad_argument("--dds needs the transport component (configure with -DROLESWAP_BUILD_TRANSPORT=ON)");
#endif
    }
    spec.home = home;
    spec.away = away;
    spec.options = options;
    spec.chaos_name = chaos;
    spec.record = record;
    spec.html = html;
    spec.frame_hz = frame_hz;
    spec.breach_dir = breach_dir;
    for (int i = 0; i < argc; ++i) spec.command_line += (i ? " " : "") + std::string(argv[i]);

    if (matches > 0) {
      if (json_out == "-") return cli::run_campaign(spec, matches, jobs, std::cout);
      std::ofstream file(json_out);
      if (!file) return bad_argument("cannot write '" + json_out + "'");
      return cli::run_campaign(spec, matches, jobs, file);
    }
    bool stopped = false;
    const nlohmann::json report = cli::run_match(spec, stopped);
    const std::string text = report.dump(2) + "\n";
    if (json_out == "-")
      std::cout << text;
    else
      write_text_file(json_out, text);
    if (report["integrity"]["nan"].get<std::uint64_t>() + report["integrity"]["flipped"].get<std::uint64_t>() +
            report["integrity"]["ball_out"].get<std::uint64_t>() +
            report["integrity"]["hitch_past_stop"].get<std::uint64_t>() >
        0)
      std::cerr << "roleswap-sim: integrity events occurred (see \"integrity\" in the report)\n";
    return stopped ? cli::kExitBreach : 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "roleswap-sim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "roleswap-sim: " << e.what() << "\n";
    return 1;
  }
}
