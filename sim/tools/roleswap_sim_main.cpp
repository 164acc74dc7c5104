// roleswap-sim: plays one simulated match and prints (or writes) its JSON report; optionally
// records it for the replay viewer. Exit codes: 0 ok, 1 runtime failure, 2 bad arguments.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "roleswap/sim/match.hpp"
#include "roleswap/sim/recorder.hpp"

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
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
  app.add_option("--seconds", seconds, "simulated match length in seconds")->check(CLI::Range(0.0, 36000.0));
  app.add_option("--seed", seed, "match seed (every random stream derives from it)");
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  TeamRegistry& registry = TeamRegistry::instance();
  if (list_teams) {
    for (const auto& [name, description] : registry.list()) std::cout << name << "\t" << description << "\n";
    return 0;
  }
  for (const std::string* name : {&home, &away})
    if (!registry.contains(*name)) {
      std::string known;
      for (const auto& [n, d] : registry.list()) known += (known.empty() ? "" : ", ") + n;
      std::cerr << "roleswap-sim: unknown team '" << *name << "' (known: " << known << ")\n";
      return 2;
    }
  if (!record.empty() && !ends_with(record, ".html") && !ends_with(record, ".json")) {
    std::cerr << "roleswap-sim: --record needs a .html or .json file name, got '" << record << "'\n";
    return 2;
  }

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
    MatchConfig config;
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
    Match match(config, registry.make(home, robots, derive_seed(seed, 0, Stream::team)),
                registry.make(away, robots, derive_seed(seed, 1, Stream::team)));
    Recorder recorder;
    const bool recording = !record.empty() || !html.empty();
    if (recording) match.attach_recorder(&recorder, 1.0 / frame_hz);
    match.run();
    const nlohmann::json report = to_json(match.report(), config);
    if (recording) {
      recorder.finish(report);
      const nlohmann::json rec = recorder.to_json();
      if (!record.empty()) write_text_file(record, ends_with(record, ".html") ? viewer_html(rec) : rec.dump());
      if (!html.empty()) write_text_file(html, viewer_html(rec));
    }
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
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "roleswap-sim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "roleswap-sim: " << e.what() << "\n";
    return 1;
  }
}
