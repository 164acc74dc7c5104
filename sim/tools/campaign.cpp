#include "campaign.hpp"

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <stdexcept>
#include <thread>

#include "roleswap/sim/recorder.hpp"

namespace roleswap::sim::cli {

namespace {

void add_team_extras(nlohmann::json& report, Match& match) {
  std::uint64_t breaches = 0;
  nlohmann::json extras = nlohmann::json::object();
  for (TeamSide side : {TeamSide::home, TeamSide::away}) {
    auto* h = dynamic_cast<HammerheadsTeam*>(&match.team(side));
    if (!h) {
      extras[to_string(side)] = nullptr;
      continue;
    }
    extras[to_string(side)] = h->report_json();
    if (h->uses_protocol()) breaches += h->monitor().report().double_role_moments;
  }
  report["hammerheads"] = extras;
  report["breaches"] = breaches;
}

std::optional<TeamSide> stopping_side(Match& match) {
  for (TeamSide side : {TeamSide::home, TeamSide::away})
    if (auto* h = dynamic_cast<HammerheadsTeam*>(&match.team(side)); h && h->monitor().stop_requested()) return side;
  return std::nullopt;
}

std::unique_ptr<Match> make_match(const RunSpec& spec) {
  const TeamRegistry& registry = TeamRegistry::instance();
  const std::uint64_t seed = spec.config.seed;
  return std::make_unique<Match>(spec.config, registry.make(spec.home, spec.config.world.robots_per_team,
                                                            derive_seed(seed, 0, Stream::team)),
                                 registry.make(spec.away, spec.config.world.robots_per_team,
                                               derive_seed(seed, 1, Stream::team)));
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Plays until the end or until a monitor asks to stop, in control periods.
void play(Match& match, const RunSpec& spec, double until) {
  while (!match.finished() && match.world().time() + 1e-9 < until) {
    match.run_for(std::min(spec.config.control_period, until - match.world().time()));
    if (stopping_side(match)) return;
  }
}

}  // namespace

nlohmann::json run_match(const RunSpec& spec, bool& stopped) {
  auto match = make_match(spec);
  Recorder recorder;
  const bool recording = !spec.record.empty() || !spec.html.empty();
  if (recording) match->attach_recorder(&recorder, 1.0 / spec.frame_hz);
  play(*match, spec, spec.config.seconds);
  nlohmann::json report = to_json(match->report(), spec.config);
  report["chaos_preset"] = spec.chaos_name;
  add_team_extras(report, *match);
  const std::optional<TeamSide> side = stopping_side(*match);
  stopped = side.has_value();
  if (stopped) {
    const auto* stopper = dynamic_cast<const HammerheadsTeam*>(&match->team(*side));
    const MonitorReport& mr = stopper->monitor().report();
    const double tick = static_cast<double>(stopper->monitor().first_breach_at()) * 1e-6;
    // A replay up to the breach: the match is deterministic, so play it again with a recorder.
    auto again = make_match(spec);
    Recorder rec;
    again->attach_recorder(&rec, 1.0 / spec.frame_hz);
    play(*again, spec, tick + spec.config.control_period);
    nlohmann::json partial = to_json(again->report(), spec.config);
    add_team_extras(partial, *again);
    rec.event(again->world().time(), "breach", mr.breaches.empty() ? "breach" : mr.breaches.front().describe());
    rec.finish(partial);
    std::filesystem::create_directories(spec.breach_dir);
    const std::string stem = spec.breach_dir + "/breach-seed" + std::to_string(spec.config.seed);
    write_text_file(stem + ".html", viewer_html(rec.to_json()));
    nlohmann::json info = {{"seed", spec.config.seed},
                           {"tick", tick},
                           {"command", spec.command_line},
                           {"replay", stem + ".html"},
                           {"team", to_string(*side)},
                           {"breaches", report["hammerheads"][to_string(*side)]["monitor"]["breaches"]}};
    write_text_file(stem + ".json", info.dump(2) + "\n");
    report["stopped"] = {{"tick", tick}, {"replay", stem + ".html"}, {"info", stem + ".json"}};
    std::cerr << "roleswap-sim: invariant breach at t = " << tick << " s, seed " << spec.config.seed
              << " (" << (mr.breaches.empty() ? "?" : mr.breaches.front().describe()) << "); replay: " << stem
              << ".html\n";
  }
  if (recording) {
    recorder.finish(report);
    const nlohmann::json rec = recorder.to_json();
    if (!spec.record.empty()) write_text_file(spec.record, ends_with(spec.record, ".html") ? viewer_html(rec) : rec.dump());
    if (!spec.html.empty()) write_text_file(spec.html, viewer_html(rec));
  }
  return report;
}

double t95(std::size_t n) {
  // Two-sided 95 % quantiles of Student's t for n-1 degrees of freedom (n = 2..31), then normal-ish.
  static constexpr double kT[] = {0,     0,     12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262,
                                  2.228, 2.201, 2.179,  2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                  2.080, 2.074, 2.069,  2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (n < 2) return 0;
  if (n < sizeof kT / sizeof kT[0]) return kT[n];
  if (n <= 41) return 2.021;
  if (n <= 61) return 2.000;
  if (n <= 121) return 1.980;
  return 1.960;
}

namespace {

// The metrics of one match that the summary averages (home-team centred: experiments put the team
// under test at home).
std::map<std::string, double> metrics_of(const nlohmann::json& r) {
  std::map<std::string, double> m;
  auto num = [](const nlohmann::json& j) { return j.is_number() ? j.get<double>() : NAN; };
  m["goals_home"] = num(r["goals"]["home"]);
  m["goals_away"] = num(r["goals"]["away"]);
  m["goal_difference"] = m["goals_home"] - m["goals_away"];
  m["possession_home"] = num(r["possession"]["home"]);
  m["interference_home"] = num(r["interference"]["home"]);
  m["interference_away"] = num(r["interference"]["away"]);
  m["goal_unguarded_home"] = num(r["goal_unguarded"]["home"]);
  m["distance_home"] = num(r["distance"]["home"]);
  m["role_changes_home"] = num(r["role_changes"]["home"]);
  m["real_time_factor"] = num(r["real_time_factor"]);
  const auto& sw = r["teams"]["home"]["swaps"];
  m["swaps_attempted_home"] = num(sw["attempted"]);
  m["swaps_committed_home"] = num(sw["committed"]);
  m["swaps_aborted_home"] = num(sw["aborted"]);
  m["swaps_rolled_back_home"] = num(sw["rolled_back"]);
  const auto& h = r["hammerheads"]["home"];
  if (h.is_object()) {
    m["wasted_travel_home"] = num(h["wasted_travel"]);
    const auto& mon = h["monitor"];
    if (mon["enabled"].get<bool>()) {
      m["double_role_moments_home"] = num(mon["double_role_moments"]);
      m["double_role_seconds_home"] = num(mon["double_role_seconds"]);
      m["roleless_seconds_home"] = num(mon["roleless_total"]);
      m["claim_overlap_seconds_home"] = num(mon["claim_overlap_seconds"]);
    }
    if (h["network"].is_object()) m["loss_fraction_home"] = num(h["network"]["loss_fraction"]);
  }
  return m;
}

}  // namespace

nlohmann::json summarise(const std::vector<nlohmann::json>& reports) {
  std::map<std::string, std::vector<double>> values;
  std::uint64_t breaches = 0, stopped = 0, failed = 0;
  SwapCounters swaps;
  std::vector<std::uint64_t> seeds;
  for (const auto& r : reports) {
    if (r.contains("error")) {
      ++failed;
      continue;
    }
    seeds.push_back(r["seed"].get<std::uint64_t>());
    for (const auto& [k, v] : metrics_of(r))
      if (std::isfinite(v)) values[k].push_back(v);
    breaches += r.value("breaches", std::uint64_t{0});
    if (r.contains("stopped")) ++stopped;
    const auto& s = r["swaps"];
    swaps.attempted += s["attempted"].get<std::uint64_t>();
    swaps.committed += s["committed"].get<std::uint64_t>();
    swaps.aborted += s["aborted"].get<std::uint64_t>();
    swaps.rolled_back += s["rolled_back"].get<std::uint64_t>();
  }
  nlohmann::json metrics = nlohmann::json::object();
  for (const auto& [k, v] : values) {
    const double n = static_cast<double>(v.size());
    double mean = 0, var = 0;
    for (double x : v) mean += x;
    mean /= n;
    for (double x : v) var += (x - mean) * (x - mean);
    const double sd = v.size() > 1 ? std::sqrt(var / (n - 1)) : 0.0;
    const double half = t95(v.size()) * sd / std::sqrt(n);
    metrics[k] = {{"mean", mean}, {"ci95", {mean - half, mean + half}}, {"sd", sd}, {"n", v.size()}};
  }
  return {{"summary",
           {{"matches", reports.size()},
            {"failed", failed},
            {"seeds", seeds.empty() ? nlohmann::json(nullptr) : nlohmann::json{seeds.front(), seeds.back()}},
            {"metrics", metrics},
            {"breaches", breaches},
            {"stopped", stopped},
            {"swaps",
             {{"attempted", swaps.attempted}, {"committed", swaps.committed}, {"aborted", swaps.aborted},
              {"rolled_back", swaps.rolled_back}}}}}};
}

int run_campaign(const RunSpec& spec, int matches, int jobs, std::ostream& out) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::clamp(jobs, 1, std::min(cores, std::max(1, matches)));
  struct Child {
    pid_t pid = -1;
    int fd = -1;
    int index = 0;
    std::string text;
  };
  std::vector<Child> running;
  std::vector<std::string> lines(static_cast<std::size_t>(matches));
  std::vector<bool> done(static_cast<std::size_t>(matches), false);
  std::vector<nlohmann::json> reports(static_cast<std::size_t>(matches));
  int next = 0, flushed = 0, exit_code = 0;
  std::cout.flush();
  std::cerr.flush();
  out.flush();
  auto launch = [&](int index) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {  // the child: one match, its report on the pipe, nothing else
      close(fds[0]);
      int code = 0;
      std::string text;
      try {
        RunSpec mine = spec;
        mine.config.seed = spec.config.seed + static_cast<std::uint64_t>(index);
        bool stopped = false;
        text = run_match(mine, stopped).dump() + "\n";
        if (stopped) code = kExitBreach;
      } catch (const std::exception& e) {
        text = nlohmann::json{{"seed", spec.config.seed + static_cast<std::uint64_t>(index)}, {"error", e.what()}}.dump() + "\n";
        code = 1;
      }
      std::size_t off = 0;
      while (off < text.size()) {
        const ssize_t w = write(fds[1], text.data() + off, text.size() - off);
        if (w <= 0) break;
        off += static_cast<std::size_t>(w);
      }
      close(fds[1]);
      _exit(code);
    }
    close(fds[1]);
    running.push_back({pid, fds[0], index, {}});
  };
  while (next < matches || !running.empty()) {
    while (next < matches && static_cast<int>(running.size()) < jobs) launch(next++);
    std::vector<pollfd> pfds;
    for (const Child& c : running) pfds.push_back({c.fd, POLLIN, 0});
    if (poll(pfds.data(), pfds.size(), -1) < 0 && errno != EINTR) throw std::runtime_error("poll failed");
    for (std::size_t i = running.size(); i-- > 0;) {
      if (!(pfds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      Child& c = running[i];
      char buf[65536];
      const ssize_t got = read(c.fd, buf, sizeof buf);
      if (got > 0) {
        c.text.append(buf, static_cast<std::size_t>(got));
        continue;
      }
      close(c.fd);
      int status = 0;
      waitpid(c.pid, &status, 0);
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
      if (code == kExitBreach) exit_code = kExitBreach;
      else if (code != 0 && exit_code == 0) exit_code = 1;
      const auto idx = static_cast<std::size_t>(c.index);
      try {
        reports[idx] = nlohmann::json::parse(c.text);
      } catch (const std::exception&) {
        reports[idx] = {{"seed", spec.config.seed + idx}, {"error", "the match process died (status " + std::to_string(status) + ")"}};
      }
      lines[idx] = reports[idx].dump();
      done[idx] = true;
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
    }
    while (flushed < matches && done[static_cast<std::size_t>(flushed)]) {
      out << lines[static_cast<std::size_t>(flushed)] << "\n";
      out.flush();
      ++flushed;
    }
  }
  out << summarise(reports).dump() << "\n";
  out.flush();
  return exit_code;
}

}  // namespace roleswap::sim::cli
