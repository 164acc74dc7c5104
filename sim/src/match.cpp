#include "roleswap/sim/match.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <time.h>

#include <nlohmann/json.hpp>

#include "roleswap/hash.hpp"
#include "roleswap/rng.hpp"
#include "roleswap/sim/recorder.hpp"

namespace roleswap::sim {

std::uint64_t derive_seed(std::uint64_t match_seed, int owner, Stream purpose) {
  SplitMix64 a(match_seed);
  const std::uint64_t base = a.next();
  SplitMix64 b(base ^ (static_cast<std::uint64_t>(owner + 1) * 0xD1B54A32D192ED03ull) ^
               (static_cast<std::uint64_t>(purpose) * 0x8CB92BA72F3D8DD7ull));
  b.next();
  return b.next();
}

namespace {

constexpr double kPi = 3.14159265358979323846;

double gaussian(SplitMix64& rng) {
  // Box-Muller from two uniforms; 1 - unit() is in (0, 1] so the log is finite.
  const double u1 = 1.0 - rng.unit(), u2 = rng.unit();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
}

// World <-> team frame: the away team sees the field rotated by half a turn.
Pose2 to_team(const Pose2& p, TeamSide side) {
  if (side == TeamSide::home) return p;
  return {-p.x, -p.y, wrap_angle(p.theta + kPi)};
}
Pose2 from_team(const Pose2& p, TeamSide side) { return to_team(p, side); }  // an involution

struct Odometry {
  Pose2 estimate;            // team frame
  double scale_left = 1, scale_right = 1, track_scale = 1;
  double travel_left = 0, travel_right = 0;  // since the last noise update
  SplitMix64 noise{0};
};

// Kick-off layout in the team frame, robot by robot; the kicking team's last robot takes the ball.
constexpr double kKickoff[8][2] = {{-3.95, 0.0}, {-2.5, 1.0}, {-2.5, -1.0}, {-1.2, 0.0},
                                   {-1.5, 1.8},  {-1.5, -1.8}, {-3.0, 1.8}, {-3.0, -1.8}};

}  // namespace

struct Match::Impl {
  int n = 0;  // robots per team
  TimeUs period_us = 50'000;
  std::vector<TimeUs> next_tick;
  std::vector<Odometry> odo;
  std::vector<SplitMix64> camera;
  std::vector<std::string> roles;
  std::vector<bool> role_known;
  std::vector<bool> kickoff_flag;
  std::vector<bool> bumped;  // since the robot's last tick
  std::vector<std::vector<Message>> inbox;
  std::vector<RobotState> states;  // this step's robot states
  MatchReport report;
  TimeUs pause_until = 0;
  double progress_x = 0, progress_y = 0, progress_timer = 0;
  std::array<double, 2> defender_timer{0, 0};
  std::array<bool, 2> defender_flagged{false, false};
  Recorder* recorder = nullptr;
  TimeUs frame_period_us = 50'000;
  TimeUs next_frame = 0;
  double wall_seconds = 0;
  double cpu_seconds = 0;
};

Match::Match(const MatchConfig& config, std::unique_ptr<TeamController> home,
             std::unique_ptr<TeamController> away)
    : config_(config), impl_(std::make_unique<Impl>()) {
  if (!home || !away) throw std::invalid_argument("a match needs two teams");
  if (home->size() != config_.world.robots_per_team || away->size() != config_.world.robots_per_team)
    throw std::invalid_argument("team sizes must equal robots_per_team");
  if (!(config_.control_period >= config_.world.physics.step && config_.control_period <= 1.0))
    throw std::invalid_argument("control period must be in [physics step, 1 s]");
  if (!(config_.seconds >= 0 && std::isfinite(config_.seconds)))
    throw std::invalid_argument("match length must be a finite number of seconds >= 0");
  world_ = std::make_unique<World>(config_.world);
  teams_[0] = std::move(home);
  teams_[1] = std::move(away);
  Impl& m = *impl_;
  m.n = config_.world.robots_per_team;
  const int total = 2 * m.n;
  m.period_us = static_cast<TimeUs>(std::llround(config_.control_period * 1e6));
  m.next_tick.resize(static_cast<std::size_t>(total));
  for (int i = 0; i < total; ++i)
    m.next_tick[static_cast<std::size_t>(i)] = config_.stagger_control ? m.period_us * i / total : 0;
  m.odo.resize(static_cast<std::size_t>(total));
  const SensorParams& sp = config_.sensors;
  for (int i = 0; i < total; ++i) {
    SplitMix64 bias(derive_seed(config_.seed, i, Stream::odometry_bias));
    Odometry& o = m.odo[static_cast<std::size_t>(i)];
    o.scale_left = 1 + sp.wheel_scale_error * (2 * bias.unit() - 1);
    o.scale_right = 1 + sp.wheel_scale_error * (2 * bias.unit() - 1);
    o.track_scale = 1 + sp.track_scale_error * (2 * bias.unit() - 1);
    o.noise = SplitMix64(derive_seed(config_.seed, i, Stream::odometry));
    m.camera.emplace_back(derive_seed(config_.seed, i, Stream::camera));
  }
  m.roles.assign(static_cast<std::size_t>(total), "");
  m.role_known.assign(static_cast<std::size_t>(total), false);
  m.kickoff_flag.assign(static_cast<std::size_t>(total), true);
  m.bumped.assign(static_cast<std::size_t>(total), false);
  m.inbox.resize(static_cast<std::size_t>(total));
  m.report.seed = config_.seed;
  for (std::size_t t = 0; t < 2; ++t) m.report.teams[t].name = teams_[t]->name();

  // Kick-off of the first half by the home team.
  kickoff(TeamSide::home);
}

Match::~Match() = default;

void Match::kickoff(TeamSide kicking) {
  Impl& m = *impl_;
  World& w = *world_;
  for (int t = 0; t < 2; ++t) {
    const auto side = static_cast<TeamSide>(t);
    for (int k = 0; k < m.n; ++k) {
      Pose2 p{kKickoff[k % 8][0], kKickoff[k % 8][1], 0};
      if (side == kicking && k == m.n - 1) p = {-0.5, 0, 0};
      const int g = t * m.n + k;
      w.place_robot(g, from_team(p, side));
      m.odo[static_cast<std::size_t>(g)].estimate = p;  // robots are re-localised when placed
      m.kickoff_flag[static_cast<std::size_t>(g)] = true;
    }
  }
  w.place_ball(0, 0);
  m.progress_x = m.progress_y = 0;
  m.progress_timer = 0;
  m.pause_until = w.time_us() + static_cast<TimeUs>(std::llround(config_.referee.kickoff_pause * 1e6));
  ++m.report.referee.kickoffs;
  m.states.resize(static_cast<std::size_t>(2 * m.n));
  for (int i = 0; i < 2 * m.n; ++i) m.states[static_cast<std::size_t>(i)] = w.robot(i);
}

void Match::attach_recorder(Recorder* recorder, double frame_period) {
  impl_->recorder = recorder;
  impl_->frame_period_us = std::max<TimeUs>(1000, static_cast<TimeUs>(std::llround(frame_period * 1e6)));
  impl_->next_frame = world_->time_us();
  if (recorder) recorder->begin(config_, teams_[0]->name(), teams_[1]->name());
  for (std::size_t t = 0; t < teams_.size(); ++t) {
    const TeamSide side = t == 0 ? TeamSide::home : TeamSide::away;
    if (!recorder) {
      teams_[t]->set_send_observer(nullptr);
      continue;
    }
    World* w = world_.get();
    teams_[t]->set_send_observer([recorder, side, w](const Message& msg) {
      recorder->message(static_cast<double>(w->time_us()) * 1e-6, side, msg);
    });
  }
}

bool Match::finished() const { return world_->time() + 1e-9 >= config_.seconds; }

const std::string& Match::role(int robot) const { return impl_->roles.at(static_cast<std::size_t>(robot)); }

Pose2 Match::odometry(int robot) const { return impl_->odo.at(static_cast<std::size_t>(robot)).estimate; }

namespace {

struct Placement {
  double x, y;
};

}  // namespace

void Match::step() {
  Impl& m = *impl_;
  World& w = *world_;
  const FieldParams& f = config_.world.field;
  const RobotParams& rp = config_.world.robot;
  const SensorParams& sp = config_.sensors;
  const double dt = config_.world.physics.step;
  const TimeUs now = w.time_us();
  const int total = 2 * m.n;
  const bool paused = now < m.pause_until;

  // --- Control ticks due now, team by team, robot by robot (a fixed order).
  for (int t = 0; t < 2; ++t) {
    const auto side = static_cast<TeamSide>(t);
    TeamController& team = *teams_[static_cast<std::size_t>(t)];
    bool began = false;
    for (int k = 0; k < m.n; ++k) {
      const auto g = static_cast<std::size_t>(t * m.n + k);
      if (now < m.next_tick[g]) continue;
      m.next_tick[g] += m.period_us;
      if (paused) {
        w.set_wheel_command(static_cast<int>(g), 0, 0);
        continue;
      }
      if (!began) {
        team.begin_tick(now);
        began = true;
      }
      // Odometry noise for the travel since the last tick (a random walk per metre travelled).
      Odometry& o = m.odo[g];
      const double nl = sp.wheel_travel_noise * std::sqrt(std::abs(o.travel_left)) * gaussian(o.noise);
      const double nr = sp.wheel_travel_noise * std::sqrt(std::abs(o.travel_right)) * gaussian(o.noise);
      o.estimate.theta = wrap_angle(o.estimate.theta + (nr - nl) / (rp.wheel_track * o.track_scale));
      o.estimate.x += (nl + nr) / 2 * std::cos(o.estimate.theta);
      o.estimate.y += (nl + nr) / 2 * std::sin(o.estimate.theta);
      o.travel_left = o.travel_right = 0;

      const RobotState& s = m.states[g];
      Perception p;
      p.now = now;
      p.self = static_cast<RobotId>(k);
      p.team_size = m.n;
      p.side = side;
      p.odometry = o.estimate;
      p.wheel_left = s.wheel_left;
      p.wheel_right = s.wheel_right;
      p.field = &f;
      p.robot = &rp;
      p.ball_in_scoop = w.ball_in_scoop(static_cast<int>(g), sp.scoop_depth_margin);
      p.bumped = m.bumped[g];
      m.bumped[g] = false;
      p.kickoff = m.kickoff_flag[g];
      m.kickoff_flag[g] = false;
      // Camera: everything within range and field of view, with noise and misses.
      SplitMix64& rng = m.camera[g];
      auto see = [&](double ox, double oy, double range_limit) -> std::optional<Detection> {
        const double dx = ox - s.pose.x, dy = oy - s.pose.y;
        const double range = std::hypot(dx, dy);
        const double bearing = wrap_angle(std::atan2(dy, dx) - s.pose.theta);
        if (range > range_limit || std::abs(bearing) > sp.camera_fov / 2) return std::nullopt;
        if (rng.unit() < sp.miss_probability) return std::nullopt;
        Detection d;
        d.range = std::max(0.0, range + (sp.range_noise_rel * range + sp.range_noise_abs) * gaussian(rng));
        d.bearing = wrap_angle(bearing + sp.bearing_noise * gaussian(rng));
        return d;
      };
      const BallState b = w.ball();
      p.ball = see(b.x, b.y, sp.camera_range);
      for (int j = 0; j < total; ++j) {
        if (j == static_cast<int>(g)) continue;
        const RobotState& o2 = m.states[static_cast<std::size_t>(j)];
        if (auto d = see(o2.pose.x, o2.pose.y, sp.camera_range))
          (World::team_of(j, m.n) == side ? p.teammates : p.opponents).push_back(*d);
      }
      const double own_x = side == TeamSide::home ? -f.half_length() : f.half_length();
      p.own_goal = see(own_x, 0, sp.goal_range);
      p.opponent_goal = see(-own_x, 0, sp.goal_range);
      auto& inbox = m.inbox[g];
      inbox.clear();
      team.bus().receive(static_cast<RobotId>(k), now, inbox);
      p.inbox = inbox;

      ControlOutput out = team.control(static_cast<RobotId>(k), p);
      w.set_wheel_command(static_cast<int>(g), out.wheels.left, out.wheels.right);
      for (Message& msg : out.outbox) {
        msg.from = static_cast<RobotId>(k);
        msg.sent = now;
        if (m.recorder) m.recorder->message(static_cast<double>(now) * 1e-6, side, msg);
        team.bus().send(msg, now);
      }
      std::string role = team.role(static_cast<RobotId>(k));
      if (m.role_known[g] && role != m.roles[g]) ++m.report.teams[static_cast<std::size_t>(t)].role_changes;
      m.roles[g] = std::move(role);
      m.role_known[g] = true;
    }
  }

  // --- Physics.
  w.step();
  for (int i = 0; i < total; ++i) {
    m.states[static_cast<std::size_t>(i)] = w.robot(i);
    if (w.bumped(i)) m.bumped[static_cast<std::size_t>(i)] = true;
  }

  // --- Odometry integration from the wheels' turning (slip goes unnoticed, as on the robot).
  for (int i = 0; i < total; ++i) {
    Odometry& o = m.odo[static_cast<std::size_t>(i)];
    const RobotState& s = m.states[static_cast<std::size_t>(i)];
    const double dl = s.wheel_left * dt * o.scale_left, dr = s.wheel_right * dt * o.scale_right;
    const double ds = (dl + dr) / 2, dth = (dr - dl) / (rp.wheel_track * o.track_scale);
    o.estimate.x += ds * std::cos(o.estimate.theta + dth / 2);
    o.estimate.y += ds * std::sin(o.estimate.theta + dth / 2);
    o.estimate.theta = wrap_angle(o.estimate.theta + dth);
    o.travel_left += dl;
    o.travel_right += dr;
  }

  // --- Referee.
  auto nearest_clear_spot = [&](double x, double y) {
    auto spots = f.penalty_spots();
    std::sort(spots.begin(), spots.end(), [&](const auto& a, const auto& b2) {
      const double da = std::hypot(a[0] - x, a[1] - y), db = std::hypot(b2[0] - x, b2[1] - y);
      return da != db ? da < db : (a[0] != b2[0] ? a[0] < b2[0] : a[1] < b2[1]);
    });
    const double c = config_.referee.spot_clearance;
    for (const auto& s : spots) {
      bool clear = true;
      for (const RobotState& r : m.states) {
        const double tcx = r.trailer.x - std::cos(r.trailer.theta) * rp.trailer_length / 2;
        const double tcy = r.trailer.y - std::sin(r.trailer.theta) * rp.trailer_length / 2;
        if (std::hypot(r.pose.x - s[0], r.pose.y - s[1]) < c ||
            (rp.with_trailer && std::hypot(tcx - s[0], tcy - s[1]) < c))
          clear = false;
      }
      if (clear) return Placement{s[0], s[1]};
    }
    return Placement{spots[0][0], spots[0][1]};
  };
  const double t_now = w.time();
  if (w.nan_now()) {
    if (m.recorder) m.recorder->event(t_now, "integrity", "nan");
    kickoff(TeamSide::home);
  }
  for (int i : w.flipped_now()) {
    const RobotState& s = m.states[static_cast<std::size_t>(i)];
    const double x = std::clamp(s.pose.x, -f.half_length() + 0.5, f.half_length() - 0.5);
    const double y = std::clamp(s.pose.y, -f.half_width() + 0.5, f.half_width() - 0.5);
    w.place_robot(i, {x, y, s.pose.theta});
    ++m.report.referee.robots_righted;
    if (m.recorder) m.recorder->event(t_now, "integrity", "flipped robot " + std::to_string(i));
  }
  BallState b = w.ball();
  if (w.ball_out_now()) {
    const Placement pl = nearest_clear_spot(std::clamp(b.x, -f.half_length(), f.half_length()),
                                            std::clamp(b.y, -f.half_width(), f.half_width()));
    w.place_ball(pl.x, pl.y);
    ++m.report.referee.ball_out_restarts;
    if (m.recorder) m.recorder->event(t_now, "integrity", "ball out");
    m.progress_x = pl.x;
    m.progress_y = pl.y;
    m.progress_timer = 0;
    b = w.ball();
  }
  const double r = config_.world.ball.radius;
  if (std::abs(b.y) < f.goal_width / 2 && std::abs(b.x) > f.half_length() + r) {
    const TeamSide scorer = b.x > 0 ? TeamSide::home : TeamSide::away;
    ++m.report.teams[static_cast<std::size_t>(scorer)].goals;
    m.report.goals.push_back({t_now, scorer});
    if (m.recorder) m.recorder->event(t_now, "goal", to_string(scorer));
    kickoff(scorer == TeamSide::home ? TeamSide::away : TeamSide::home);
    b = w.ball();
  }
  if (std::hypot(b.x - m.progress_x, b.y - m.progress_y) > config_.referee.progress_distance) {
    m.progress_x = b.x;
    m.progress_y = b.y;
    m.progress_timer = 0;
  } else if ((m.progress_timer += dt) >= config_.referee.no_progress_seconds) {
    const Placement pl = nearest_clear_spot(b.x, b.y);
    w.place_ball(pl.x, pl.y);
    ++m.report.referee.no_progress_restarts;
    if (m.recorder) m.recorder->event(t_now, "referee", "no progress: ball to spot");
    m.progress_x = pl.x;
    m.progress_y = pl.y;
    m.progress_timer = 0;
  }

  // --- Statistics of the report.
  const MetricParams& mp = config_.metrics;
  const double reach = 2 * std::hypot(rp.drive_length / 2, rp.drive_width / 2) + mp.interference_gap;
  std::array<bool, 2> has_ball{false, false};
  for (int t = 0; t < 2; ++t) {
    TeamReport& tr = m.report.teams[static_cast<std::size_t>(t)];
    const auto side = static_cast<TeamSide>(t);
    bool interfering = false, guarded = false;
    int defenders = 0;
    for (int k = 0; k < m.n; ++k) {
      const int g = t * m.n + k;
      const RobotState& s = m.states[static_cast<std::size_t>(g)];
      tr.distance += std::abs(s.speed) * dt;
      for (int k2 = k + 1; k2 < m.n; ++k2) {
        const RobotState& s2 = m.states[static_cast<std::size_t>(t * m.n + k2)];
        if (w.pair_contact(g, t * m.n + k2) || std::hypot(s.pose.x - s2.pose.x, s.pose.y - s2.pose.y) < reach)
          interfering = true;
      }
      const Pose2 tp = to_team(s.pose, side);
      if (tp.x < -f.half_length() + mp.guard_depth && std::abs(tp.y) <= mp.guard_half_width) guarded = true;
      if (tp.x < -f.half_length() + f.penalty_area_depth && std::abs(tp.y) <= f.penalty_area_width / 2)
        ++defenders;
      if (std::hypot(b.x - s.pose.x, b.y - s.pose.y) <= mp.possession_distance ||
          w.ball_in_scoop(g, sp.scoop_depth_margin))
        has_ball[static_cast<std::size_t>(t)] = true;
    }
    if (interfering) tr.interference += dt;
    if (!guarded) tr.goal_unguarded += dt;
    if (defenders >= 2) {
      tr.second_defender.seconds += dt;
      m.defender_timer[static_cast<std::size_t>(t)] += dt;
      if (m.defender_timer[static_cast<std::size_t>(t)] > config_.referee.second_defender_limit &&
          !m.defender_flagged[static_cast<std::size_t>(t)]) {
        ++tr.second_defender.violations;
        m.defender_flagged[static_cast<std::size_t>(t)] = true;
        if (m.recorder) m.recorder->event(t_now, "referee", std::string("second defender: ") + to_string(side));
      }
    } else {
      m.defender_timer[static_cast<std::size_t>(t)] = 0;
      m.defender_flagged[static_cast<std::size_t>(t)] = false;
    }
  }
  if (has_ball[0] && has_ball[1])
    m.report.possession_contested += dt;
  else if (has_ball[0])
    m.report.teams[0].possession += dt;
  else if (has_ball[1])
    m.report.teams[1].possession += dt;
  else
    m.report.possession_free += dt;

  if (m.recorder && w.time_us() >= m.next_frame) {
    m.recorder->frame(w.time(), w, m.roles);
    m.next_frame += m.frame_period_us;
  }
}

namespace {
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}
}  // namespace

void Match::run_for(double seconds) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = thread_cpu_seconds();
  const std::uint64_t steps = static_cast<std::uint64_t>(std::llround(seconds / config_.world.physics.step));
  stopped_ = false;
  for (std::uint64_t i = 0; i < steps; ++i) {
    step();
    if (observer_ && !observer_(*this)) {
      stopped_ = true;
      break;
    }
  }
  impl_->cpu_seconds += thread_cpu_seconds() - cpu_start;
  impl_->wall_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Match::run() {
  const double remaining = config_.seconds - world_->time();
  if (remaining > 0) run_for(remaining);
}

MatchReport Match::report() const {
  MatchReport r = impl_->report;
  r.sim_seconds = world_->time();
  r.wall_seconds = impl_->wall_seconds;
  r.real_time_factor = r.wall_seconds > 0 ? r.sim_seconds / r.wall_seconds : 0;
  r.cpu_seconds = impl_->cpu_seconds;
  const double len = std::max(r.sim_seconds, 1e-12);
  for (std::size_t t = 0; t < 2; ++t) {
    r.teams[t].possession /= len;
    r.teams[t].swaps = teams_[t]->swaps();
    r.teams[t].messages = teams_[t]->bus().counters();
  }
  r.possession_contested /= len;
  r.possession_free /= len;
  r.integrity = world_->integrity();
  r.state_hash = state_hash();
  r.physics_steps = world_->steps();
  r.contacts = world_->stats().contacts;
  return r;
}

std::uint64_t Match::state_hash() const {
  const Impl& m = *impl_;
  std::vector<double> v;
  v.push_back(static_cast<double>(world_->state_hash() >> 11));
  for (const Odometry& o : m.odo) v.insert(v.end(), {o.estimate.x, o.estimate.y, o.estimate.theta});
  for (const TeamReport& t : m.report.teams) v.push_back(t.goals);
  v.push_back(m.progress_timer);
  return stable_hash(reinterpret_cast<const std::uint8_t*>(v.data()), v.size() * sizeof(double));
}

nlohmann::json to_json(const MatchReport& r, const MatchConfig& config) {
  using nlohmann::json;
  auto per_team = [&](auto get) { return json{{"home", get(r.teams[0])}, {"away", get(r.teams[1])}}; };
  SwapCounters total = r.teams[0].swaps;
  total += r.teams[1].swaps;
  auto swaps_json = [](const SwapCounters& s) {
    return json{{"attempted", s.attempted}, {"committed", s.committed}, {"aborted", s.aborted},
                {"rolled_back", s.rolled_back}};
  };
  char hash[24];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(r.state_hash));
  json goals = json::array();
  for (const GoalEvent& g : r.goals) goals.push_back({{"time", g.time}, {"scorer", to_string(g.scorer)}});
  const char* space = config.world.space == SpaceKind::simple ? "simple"
                      : config.world.space == SpaceKind::hash ? "hash"
                                                              : "sweep_and_prune";
  return json{
      {"seed", r.seed},
      {"home", r.teams[0].name},
      {"away", r.teams[1].name},
      {"robots_per_team", config.world.robots_per_team},
      {"sim_seconds", r.sim_seconds},
      {"wall_seconds", r.wall_seconds},
      {"real_time_factor", r.real_time_factor},
      {"cpu_seconds", r.cpu_seconds},
      {"real_time_factor_cpu", r.cpu_seconds > 0 ? r.sim_seconds / r.cpu_seconds : 0.0},
      {"goals", per_team([](const TeamReport& t) { return t.goals; })},
      {"possession",
       {{"home", r.teams[0].possession}, {"away", r.teams[1].possession},
        {"contested", r.possession_contested}, {"free", r.possession_free}}},
      {"interference", per_team([](const TeamReport& t) { return t.interference; })},
      {"goal_unguarded", per_team([](const TeamReport& t) { return t.goal_unguarded; })},
      {"role_changes", per_team([](const TeamReport& t) { return t.role_changes; })},
      {"swaps", swaps_json(total)},
      {"integrity",
       {{"nan", r.integrity.nan}, {"flipped", r.integrity.flipped}, {"ball_out", r.integrity.ball_out},
        {"hitch_past_stop", r.integrity.hitch_past_stop}}},
      {"second_defender", per_team([](const TeamReport& t) {
         return json{{"violations", t.second_defender.violations}, {"seconds", t.second_defender.seconds}};
       })},
      {"referee",
       {{"kickoffs", r.referee.kickoffs}, {"no_progress_restarts", r.referee.no_progress_restarts},
        {"ball_out_restarts", r.referee.ball_out_restarts}, {"robots_righted", r.referee.robots_righted}}},
      {"messages", per_team([](const TeamReport& t) {
         return json{{"sent", t.messages.sent}, {"delivered", t.messages.delivered}, {"dropped", t.messages.dropped}};
       })},
      {"distance", per_team([](const TeamReport& t) { return t.distance; })},
      {"teams", per_team([&](const TeamReport& t) { return json{{"name", t.name}, {"swaps", swaps_json(t.swaps)}}; })},
      {"goal_events", goals},
      {"physics",
       {{"step", config.world.physics.step}, {"quickstep_iterations", config.world.physics.quickstep_iterations},
        {"space", space}, {"steps", r.physics_steps}, {"contacts", r.contacts}}},
      {"control_period", config.control_period},
      {"state_hash", hash},
  };
}

}  // namespace roleswap::sim
