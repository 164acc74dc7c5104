// A match: the world, two teams at their control rate, sensing, the referee, the statistics of the
// report and (optionally) a recording. Everything runs in simulation time on one thread, so that a
// seed replays bit for bit.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "roleswap/sim/controller.hpp"
#include "roleswap/sim/params.hpp"
#include "roleswap/sim/world.hpp"

namespace roleswap::sim {

class Recorder;

struct MatchConfig {
  WorldConfig world;
  SensorParams sensors;
  RefereeParams referee;
  MetricParams metrics;
  double seconds = 60;           ///< simulated length of the match
  std::uint64_t seed = 1;        ///< every random stream of the match derives from it
  double control_period = 0.05;  ///< s: the robots' control rate (20 Hz, docs/sim.md)
  bool stagger_control = true;   ///< spread the robots' ticks over the period (as real robots are)
};

/// Seed of one random stream, from the match seed, a robot (or team) and a purpose.
enum class Stream : std::uint64_t { camera = 1, odometry = 2, odometry_bias = 3, team = 4, network = 5 };
std::uint64_t derive_seed(std::uint64_t match_seed, int owner, Stream purpose);

struct SecondDefender {
  std::uint64_t violations = 0;  ///< times a second defender stayed past the limit
  double seconds = 0;            ///< total time with two or more defenders in the penalty area
};

struct TeamReport {
  std::string name;
  int goals = 0;
  double possession = 0;          ///< fraction of the match this team had the ball
  double interference = 0;        ///< s with two teammates touching or closer than the gap
  double goal_unguarded = 0;      ///< s with no robot of the team guarding its goal
  std::uint64_t role_changes = 0;
  SwapCounters swaps;
  SecondDefender second_defender;
  BusCounters messages;
  double distance = 0;            ///< m driven by the team's drive units
};

struct RefereeCounters {
  std::uint64_t kickoffs = 0;
  std::uint64_t no_progress_restarts = 0;  ///< ball put on the nearest spot after no progress
  std::uint64_t ball_out_restarts = 0;     ///< ball put back after it left the field
  std::uint64_t robots_righted = 0;        ///< flipped robots put back on their wheels
};

struct GoalEvent {
  double time = 0;
  TeamSide scorer = TeamSide::home;
};

struct MatchReport {
  std::uint64_t seed = 0;
  double sim_seconds = 0;
  double wall_seconds = 0;
  double real_time_factor = 0;
  double cpu_seconds = 0;         ///< CPU time of this thread in run()/run_for() (a shared machine's
                                  ///< wall clock includes other processes' turns)
  std::array<TeamReport, 2> teams;
  double possession_contested = 0;
  double possession_free = 0;
  IntegrityCounters integrity;
  RefereeCounters referee;
  std::vector<GoalEvent> goals;
  std::uint64_t state_hash = 0;
  std::uint64_t physics_steps = 0;
  std::uint64_t contacts = 0;
};

/// The report as JSON (schema in docs/sim.md). Only wall_seconds, cpu_seconds and the two
/// real-time factors depend on anything but the configuration and the seed.
nlohmann::json to_json(const MatchReport& report, const MatchConfig& config);

class Match {
 public:
  Match(const MatchConfig& config, std::unique_ptr<TeamController> home,
        std::unique_ptr<TeamController> away);
  ~Match();
  Match(const Match&) = delete;
  Match& operator=(const Match&) = delete;

  /// Records every frame_period seconds of play (and every message) into `recorder`.
  void attach_recorder(Recorder* recorder, double frame_period = 0.05);

  /// One physics step, with the control ticks, referee decisions and statistics due at it.
  void step();
  /// Steps until the match's configured length (or `seconds` more of simulation time), or until
  /// the observer returns false.
  void run();
  void run_for(double seconds);
  bool finished() const;
  /// Called after every step (an invariant monitor, say); returning false stops run()/run_for()
  /// at that step, and stopped() tells.
  void set_observer(std::function<bool(const Match&)> observer) { observer_ = std::move(observer); }
  bool stopped() const { return stopped_; }
  /// The role label a robot's controller reported at its last tick ("" before its first).
  const std::string& role(int robot) const;

  MatchReport report() const;
  const World& world() const { return *world_; }
  World& world() { return *world_; }
  const MatchConfig& config() const { return config_; }
  TeamController& team(TeamSide side) { return *teams_[static_cast<std::size_t>(side)]; }
  /// The pose estimate a robot's odometry holds, in its team frame.
  Pose2 odometry(int robot) const;
  /// Hash of the physics state and the match's own state (score, odometry, referee timers).
  std::uint64_t state_hash() const;

  struct Impl;

 private:
  void kickoff(TeamSide kicking);

  MatchConfig config_;
  std::unique_ptr<World> world_;
  std::array<std::unique_ptr<TeamController>, 2> teams_;
  std::unique_ptr<Impl> impl_;
  std::function<bool(const Match&)> observer_;
  bool stopped_ = false;
};

}  // namespace roleswap::sim
