// The CMU Hammerheads in the simulator: per robot the real soccer controller
// (roleswap::behaviours::RobotController) and the real role-swap protocol node (roleswap::Node),
// talking over the team's MessageBus (perfect, or a ChaosBus with the shared fault model).
//
// Wiring, per robot:
//   sim::Perception (odometry, camera detections, scoop switch) -> behaviours::Perception (pose,
//   ball seen or remembered by a tracker, scoop);
//   controller.step(perception, node.role(), coordination inbox, now) -> wheels, coordination
//   messages (position, have-ball, goalie: topic names, a small binary payload), an optional
//   proposal, which goes to node.initiate();
//   protocol messages travel as roleswap::encode() wire bytes (topic "roleswap"), unicast.
// The protocol is serviced (messages in, Node::tick at its deadline) at the team's tick hook, which
// the match calls at every control tick of any of the team's robots: with the default staggered
// 20 Hz control, 4 times per 50 ms (gaps of 6.25 ms and at most 31.25 ms), so a deadline is served
// at most 31.25 ms late, against the 100 ms ack timeout and 500 ms lock timeout.
//
// Also here: the 2000-style team (the same robots and behaviours with no collaboration and no role
// swaps, two forwards, paper VI.C) and the invariant monitor of the protocol team.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "roleswap/behaviours/controller.hpp"
#include "roleswap/config.hpp"
#include "roleswap/fuzz/fault_model.hpp"
#include "roleswap/node.hpp"
#include "roleswap/sim/controller.hpp"
#include "roleswap/sim/monitor.hpp"
#include "roleswap/sim/teams.hpp"

namespace roleswap::sim {

struct HammerheadsOptions {
  Variant variant = Variant::hardened;
  behaviours::PolicyKind policy = behaviours::PolicyKind::case_based;
  behaviours::Features features{};
  /// behaviours::PolicyParams::case_trigger_from (0.5: the paper's zone; 0: the whole offensive zone).
  double case_trigger_from = 0.5;
  /// The team's network: nullopt is a PerfectBus, else a ChaosBus with this configuration.
  std::optional<fuzz::FaultConfig> chaos;
  MonitorOptions monitor{};
  /// The 2000-style team: fixed roles goalie, halfback, forward, forward...; no protocol, no
  /// collaboration (features all off), no policy. `variant`, `policy`, `features` are ignored.
  bool style_2000 = false;
  /// Testing aid: at this time robot 1's node is made to take role 3 too (a forged double role),
  /// so that the monitor's stop path can be exercised end to end. kNever: never.
  TimeUs inject_double_role_at = kNever;
  std::string name = "hammerheads";
  /// Pose estimate: odometry corrected by goal sightings (behaviours::Localiser); false: raw
  /// odometry, which drifts without bound once the wheels slip.
  bool localise = true;
  /// Wraps the team's bus (the DDS mode: protocol messages over real DDS). Called once per team
  /// with the team config, the bus built from `chaos`, and the team seed; null: no wrapping.
  std::function<std::unique_ptr<MessageBus>(const TeamConfig&, std::unique_ptr<MessageBus>, std::uint64_t)> wrap_bus;
};

/// What the team measured besides the match report.
struct HammerheadsStats {
  std::array<double, kMaxRobots> distance{};        ///< m driven (odometry)
  std::array<double, kMaxRobots> return_distance{}; ///< m driven in return_home as a field player
  std::uint64_t protocol_sent = 0;
  std::uint64_t protocol_received = 0;
  std::uint64_t decode_rejected = 0;    ///< wire bytes refused by roleswap::decode
  std::uint64_t node_rejected = 0;      ///< messages refused by a node (message_rejected events)
  std::uint64_t coordination_rejected = 0;  ///< malformed coordination payloads
  std::uint64_t proposals = 0;          ///< proposals handed to Node::initiate
  std::uint64_t proposals_refused = 0;  ///< ... that it refused (busy, backing off, invalid)
  double wasted_travel() const;         ///< sum of return_distance
};

class HammerheadsTeam final : public TeamController {
 public:
  HammerheadsTeam(int size, std::uint64_t seed, const HammerheadsOptions& options);
  ~HammerheadsTeam() override;

  std::string name() const override { return options_.name; }
  int size() const override { return n_; }
  void begin_tick(TimeUs now) override;
  void set_send_observer(std::function<void(const Message&)> observer) override { send_observer_ = std::move(observer); }
  ControlOutput control(RobotId robot, const Perception& perception) override;
  std::string role(RobotId robot) const override;
  MessageBus& bus() override { return *bus_; }
  SwapCounters swaps() const override { return swaps_; }

  const HammerheadsOptions& options() const { return options_; }
  bool uses_protocol() const { return !options_.style_2000; }
  const TeamConfig& team_config() const { return cfg_; }
  const Node& node(RobotId r) const { return nodes_.at(r); }
  const behaviours::RobotController& controller(RobotId r) const { return *controllers_.at(r); }
  const InvariantMonitor& monitor() const { return monitor_; }
  const HammerheadsStats& stats() const { return stats_; }
  /// The team's extra report: options, chaos, monitor, stats (schema in docs/experiments.md).
  nlohmann::json report_json() const;

 private:
  struct Robot;
  void service(TimeUs now);
  void handle(RobotId r, const Output& out, TimeUs now, std::vector<Message>* outbox);
  void check(TimeUs now);
  RoleId role_of(RobotId r) const;

  int n_;
  HammerheadsOptions options_;
  TeamConfig cfg_;
  std::unique_ptr<MessageBus> bus_;
  std::function<void(const Message&)> send_observer_;
  std::vector<Node> nodes_;
  std::vector<std::unique_ptr<behaviours::RobotController>> controllers_;
  std::vector<Robot> robots_;
  InvariantMonitor monitor_;
  SwapCounters swaps_;
  HammerheadsStats stats_;
  bool injected_ = false;
};

/// Adds "hammerheads" (the 2001 team, configured by `options`) and "hammerheads-2000" (the baseline)
/// to the registry. The options are copied at each make(), so a host may change them before.
void register_hammerheads_teams(TeamRegistry& registry, std::shared_ptr<const HammerheadsOptions> options);

/// Parses a comma list of features to turn off: avoidance, hierarchy, claiming, goalie-support,
/// offensive-support, or "all"; throws std::invalid_argument naming an unknown one.
behaviours::Features features_without(const std::string& list);
std::optional<Variant> parse_variant(const std::string& name);
std::optional<behaviours::PolicyKind> parse_policy(const std::string& name);
const char* policy_name(behaviours::PolicyKind k);

// Coordination messages as sim payloads (exposed for tests).
Message encode_coordination(const behaviours::CoordinationMessage& m);
std::optional<behaviours::CoordinationMessage> decode_coordination(const Message& m);

}  // namespace roleswap::sim
