// The boundary between the simulator and whatever drives the robots. Per control tick, each robot's
// controller receives what that robot could know (its Perception: odometry, camera detections with
// noise and a limited field of view, the ball-in-scoop switch, its inbox) and returns wheel speeds
// and the messages it sends. A team is any set of controllers plus a message bus: the bus carries
// the team's messages in simulation time (perfect by default; a lossy or chaotic network, or a real
// transport, can be plugged in without touching the physics).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "roleswap/sim/params.hpp"
#include "roleswap/sim/world.hpp"

namespace roleswap::sim {

/// Wheel surface speeds in m/s (positive forward). The world clamps them to the robot's limits.
struct WheelCommand {
  double left = 0;
  double right = 0;
};

/// One object seen by the camera, relative to the drive unit (range from the axle centre, bearing
/// CCW from the heading). Both carry noise.
struct Detection {
  double range = 0;
  double bearing = 0;
};

/// A message between teammates. `to == kNoRobot` is a broadcast to the team. The payload is opaque
/// to the simulator (the protocol's wire bytes, say); `topic` names it for the replay viewer.
struct Message {
  RobotId from = kNoRobot;
  RobotId to = kNoRobot;
  TimeUs sent = 0;
  std::string topic;
  std::vector<std::uint8_t> payload;
};

/// Everything a robot's controller may know at one control tick. Poses are in the team frame: the
/// robot's own goal is at x = -length/2 and it attacks +x, for either team.
struct Perception {
  TimeUs now = 0;               ///< simulation time
  RobotId self = 0;             ///< index in the team
  int team_size = 0;
  TeamSide side = TeamSide::home;
  Pose2 odometry;               ///< dead-reckoned pose estimate (drifts; reset at kick-off)
  double wheel_left = 0;        ///< wheel speeds from the encoders, m/s
  double wheel_right = 0;
  std::optional<Detection> ball;
  std::vector<Detection> teammates;  ///< team colour markers: teammates are not told apart
  std::vector<Detection> opponents;
  std::optional<Detection> own_goal;       ///< centre of the goal mouth
  std::optional<Detection> opponent_goal;
  bool ball_in_scoop = false;
  bool bumped = false;          ///< the drive unit touched a wall or a robot since the last tick
  bool kickoff = false;         ///< set on the first tick after a (re)start of play
  std::span<const Message> inbox;  ///< messages delivered since the last tick
  const FieldParams* field = nullptr;
  const RobotParams* robot = nullptr;
};

/// What a controller returns for one tick.
struct ControlOutput {
  WheelCommand wheels;
  std::vector<Message> outbox;  ///< `from` and `sent` are filled in by the simulator
};

/// One robot's controller.
class RobotController {
 public:
  virtual ~RobotController() = default;
  virtual ControlOutput control(const Perception& perception) = 0;
  /// The role the robot holds now ("" for none); shown in the replay, role changes are counted.
  virtual std::string role() const { return ""; }
};

/// Swap counters a team reports (zero for teams without the role-swap protocol).
struct SwapCounters {
  std::uint64_t attempted = 0;
  std::uint64_t committed = 0;
  std::uint64_t aborted = 0;
  std::uint64_t rolled_back = 0;
  SwapCounters& operator+=(const SwapCounters& o) {
    attempted += o.attempted;
    committed += o.committed;
    aborted += o.aborted;
    rolled_back += o.rolled_back;
    return *this;
  }
};

struct BusCounters {
  std::uint64_t sent = 0;       ///< messages handed to the bus (a broadcast counts once)
  std::uint64_t delivered = 0;  ///< message copies put in an inbox
  std::uint64_t dropped = 0;    ///< message copies lost
};

/// A team's network, in simulation time. The simulator calls send() for every message a
/// controller emits and receive() for each robot at each of its ticks. Implementations must be
/// deterministic (seeded from the match seed if they are random).
class MessageBus {
 public:
  virtual ~MessageBus() = default;
  virtual void send(const Message& message, TimeUs now) = 0;
  /// Appends to `inbox` the messages due for `robot` at `now`.
  virtual void receive(RobotId robot, TimeUs now, std::vector<Message>& inbox) = 0;
  virtual BusCounters counters() const = 0;
};

/// Delivers every message, once, at each addressee's first tick strictly after it was sent.
class PerfectBus final : public MessageBus {
 public:
  explicit PerfectBus(int team_size);
  void send(const Message& message, TimeUs now) override;
  void receive(RobotId robot, TimeUs now, std::vector<Message>& inbox) override;
  BusCounters counters() const override { return counters_; }

 private:
  int team_size_;
  std::vector<std::vector<Message>> pending_;  // per addressee, in send order
  BusCounters counters_;
};

/// A team as the match sees it.
class TeamController {
 public:
  virtual ~TeamController() = default;
  virtual std::string name() const = 0;
  virtual int size() const = 0;
  /// Called once per control tick of the team, before any of its robots is controlled (the hook
  /// where a team-level network or monitor advances in simulation time).
  virtual void begin_tick(TimeUs /*now*/) {}
  virtual ControlOutput control(RobotId robot, const Perception& perception) = 0;
  virtual std::string role(RobotId robot) const = 0;
  virtual MessageBus& bus() = 0;
  virtual SwapCounters swaps() const { return {}; }
  /// Messages a team sends outside control() (from begin_tick: protocol timers, replies) are shown
  /// to this observer, so that the recorder sees every message. Teams that send only from control()
  /// need not implement it.
  virtual void set_send_observer(std::function<void(const Message&)> /*observer*/) {}
};

/// The usual team: one controller per robot, a bus, and optional hooks.
class Team final : public TeamController {
 public:
  Team(std::string name, std::vector<std::unique_ptr<RobotController>> robots,
       std::unique_ptr<MessageBus> bus = nullptr);
  std::string name() const override { return name_; }
  int size() const override { return static_cast<int>(robots_.size()); }
  void begin_tick(TimeUs now) override {
    if (tick_hook_) tick_hook_(now);
  }
  ControlOutput control(RobotId robot, const Perception& perception) override;
  std::string role(RobotId robot) const override;
  MessageBus& bus() override { return *bus_; }
  SwapCounters swaps() const override { return swap_counters_ ? swap_counters_() : SwapCounters{}; }

  void set_tick_hook(std::function<void(TimeUs)> hook) { tick_hook_ = std::move(hook); }
  void set_swap_counters(std::function<SwapCounters()> f) { swap_counters_ = std::move(f); }
  RobotController& robot(RobotId r) { return *robots_.at(r); }

 private:
  std::string name_;
  std::vector<std::unique_ptr<RobotController>> robots_;
  std::unique_ptr<MessageBus> bus_;
  std::function<void(TimeUs)> tick_hook_;
  std::function<SwapCounters()> swap_counters_;
};

/// Builds a team of `size` robots; `seed` is the team's own seed (derived from the match seed).
using TeamFactory = std::function<std::unique_ptr<TeamController>(int size, std::uint64_t seed)>;

/// Named team builders. The built-in teams are registered from the start; other libraries (the
/// real behaviours) add theirs with add() before a match is set up.
class TeamRegistry {
 public:
  static TeamRegistry& instance();
  void add(const std::string& name, std::string description, TeamFactory factory);
  bool contains(const std::string& name) const;
  /// Throws std::invalid_argument naming the known teams if `name` is unknown.
  std::unique_ptr<TeamController> make(const std::string& name, int size, std::uint64_t seed) const;
  std::vector<std::pair<std::string, std::string>> list() const;  // (name, description)

 private:
  TeamRegistry();
  struct Entry {
    std::string name, description;
    TeamFactory factory;
  };
  std::vector<Entry> entries_;
};

}  // namespace roleswap::sim
