#include "roleswap/sim/hammerheads.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "roleswap/behaviours/localiser.hpp"
#include "roleswap/behaviours/roles.hpp"
#include "roleswap/sim/chaos_bus.hpp"
#include "roleswap/sim/match.hpp"
#include "roleswap/sim/params.hpp"
#include "roleswap/wire.hpp"

namespace roleswap::sim {

namespace bh = roleswap::behaviours;

namespace {

constexpr TimeUs kBallMemoryUs = 1'000'000;  // the tracker's memory matches the controller's
constexpr const char* kProtocolTopic = "roleswap";

// ---- coordination payloads: kind, time, robot, then the kind's fields, little-endian ------------
enum class Kind : std::uint8_t { position = 1, have_ball = 2, goalie = 3 };

struct Writer {
  std::vector<std::uint8_t>& out;
  void u8(std::uint8_t v) { out.push_back(v); }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
};
struct Reader {
  const std::vector<std::uint8_t>& in;
  std::size_t i = 0;
  bool ok = true;
  std::uint8_t u8() {
    if (i + 1 > in.size()) return ok = false, 0;
    return in[i++];
  }
  std::uint64_t u64() {
    if (i + 8 > in.size()) return ok = false, 0;
    std::uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v |= std::uint64_t{in[i++]} << (8 * k);
    return v;
  }
  double f64() { return std::bit_cast<double>(u64()); }
};

}  // namespace

Message encode_coordination(const bh::CoordinationMessage& m) {
  Message out;
  Writer w{out.payload};
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bh::PositionMessage>) {
          out.topic = "position";
          w.u8(static_cast<std::uint8_t>(Kind::position));
        } else if constexpr (std::is_same_v<T, bh::HaveBallMessage>) {
          out.topic = "have-ball";
          w.u8(static_cast<std::uint8_t>(Kind::have_ball));
        } else {
          out.topic = "goalie";
          w.u8(static_cast<std::uint8_t>(Kind::goalie));
        }
        w.u64(static_cast<std::uint64_t>(x.time));
        w.u8(x.robot);
        if constexpr (std::is_same_v<T, bh::PositionMessage>) {
          w.f64(x.position.x());
          w.f64(x.position.y());
          w.f64(x.heading);
          w.u8(x.role);
        } else if constexpr (std::is_same_v<T, bh::HaveBallMessage>) {
          w.u8(x.have_ball ? 1 : 0);
          w.u8(x.role);
        } else {
          w.u8(static_cast<std::uint8_t>(x.behaviour));
          w.u8(static_cast<std::uint8_t>(x.side));
        }
      },
      m);
  return out;
}

std::optional<bh::CoordinationMessage> decode_coordination(const Message& m) {
  Reader r{m.payload};
  const auto kind = static_cast<Kind>(r.u8());
  const auto time = static_cast<TimeUs>(r.u64());
  const RobotId robot = r.u8();
  // Exact length and a sender that matches the envelope; values are checked by the world model.
  auto complete = [&] { return r.ok && r.i == m.payload.size() && robot == m.from; };
  switch (kind) {
    case Kind::position: {
      const double x = r.f64(), y = r.f64(), h = r.f64();
      const RoleId role = r.u8();
      if (!complete()) return std::nullopt;
      return bh::CoordinationMessage{bh::PositionMessage{time, robot, bh::Vec2(x, y), h, role}};
    }
    case Kind::have_ball: {
      const std::uint8_t have = r.u8();
      const RoleId role = r.u8();
      if (!complete() || have > 1) return std::nullopt;
      return bh::CoordinationMessage{bh::HaveBallMessage{time, robot, have == 1, role}};
    }
    case Kind::goalie: {
      const auto b = static_cast<bh::GoalieAction>(r.u8());
      const auto s = static_cast<bh::Side>(r.u8());
      if (!complete()) return std::nullopt;
      return bh::CoordinationMessage{bh::GoalieMessage{time, robot, b, s}};
    }
  }
  return std::nullopt;
}

double HammerheadsStats::wasted_travel() const {
  double s = 0;
  for (double d : return_distance) s += d;
  return s;
}

struct HammerheadsTeam::Robot {
  BallTracker ball;
  std::vector<bh::CoordinationMessage> inbox;
  bool have_odometry = false;
  Pose2 last_odometry{};
  RoleId fixed_role = kNoRole;  // 2000 style
  bh::PlayState last_state = bh::PlayState::search;
  RoleId last_role = kNoRole;
  bool claims = false;
  RobotId outranking_claim = kNoRobot;
  std::string shown_role = "none";
  bh::Localiser localiser{0};
  bool localised = false;
};

HammerheadsTeam::HammerheadsTeam(int size, std::uint64_t seed, const HammerheadsOptions& options)
    : n_(size), options_(options), monitor_(std::max(1, std::min(size, static_cast<int>(kMaxRobots))), options.monitor) {
  if (size < bh::kSoccerRoles || size > static_cast<int>(kMaxRobots))
    throw std::invalid_argument("the Hammerheads need 4 to 16 robots (four roles), got " + std::to_string(size));
  const auto n = static_cast<std::uint8_t>(size);
  cfg_ = bh::soccer_team_config(n, 0);
  cfg_.variant = options.variant;
  if (const char* why = check_config(cfg_)) throw std::invalid_argument(std::string("team config: ") + why);

  if (options.chaos) {
    fuzz::FaultConfig fc = *options.chaos;
    fc.robots = n;
    bus_ = std::make_unique<ChaosBus>(size, fc, derive_seed(seed, 0, Stream::network));
  } else {
    bus_ = std::make_unique<PerfectBus>(size);
  }
  if (options.wrap_bus && !options.style_2000) bus_ = options.wrap_bus(cfg_, std::move(bus_), seed);

  bh::BehaviourParams bp;
  bp.team_size = n;
  const RobotParams rp{};
  bp.drive.wheel_base = rp.wheel_track;
  bp.drive.top_speed = rp.max_wheel_speed;
  bp.policy.kind = options.policy;
  bp.policy.case_trigger_from = options.case_trigger_from;
  bp.features = options.features;
  if (options.style_2000) {
    bp.features = bh::Features{false, false, false, false, false};
    bp.policy.kind = bh::PolicyKind::none;
    options_.monitor.enabled = false;
    monitor_ = InvariantMonitor(size, options_.monitor);
  }
  SplitMix64 seeds(seed);
  robots_.resize(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) {
    const auto id = static_cast<RobotId>(r);
    nodes_.emplace_back(cfg_, id, seeds.next());
    controllers_.push_back(std::make_unique<bh::RobotController>(bp, id, seeds.next()));
    Robot& robot = robots_[static_cast<std::size_t>(r)];
    robot.fixed_role = r == 0 ? bh::role::goalie : r == 1 ? bh::role::halfback : bh::role::forward;
    robot.last_role = role_of(id);
    robot.shown_role = std::string(bh::role_name(robot.last_role));
    // Its own stream, so that the other streams' seeds stay what they were.
    robot.localiser = bh::Localiser(SplitMix64(seed ^ 0x10CA1153EEDull).next() + static_cast<std::uint64_t>(r));
  }
}

HammerheadsTeam::~HammerheadsTeam() = default;

RoleId HammerheadsTeam::role_of(RobotId r) const {
  return options_.style_2000 ? robots_[r].fixed_role : nodes_[r].role();
}

std::string HammerheadsTeam::role(RobotId r) const { return robots_.at(r).shown_role; }

void HammerheadsTeam::handle(RobotId r, const Output& out, TimeUs now, std::vector<Message>* outbox) {
  for (const Event& e : out.events) {
    switch (e.kind) {
      case EventKind::swap_started: ++swaps_.attempted; break;
      case EventKind::swap_committed: ++swaps_.committed; break;
      case EventKind::swap_aborted: ++swaps_.aborted; break;
      case EventKind::swap_rolled_back: ++swaps_.rolled_back; break;
      case EventKind::message_rejected: ++stats_.node_rejected; break;
      default: break;
    }
  }
  for (const roleswap::Message& m : out.messages) {
    Message sm;
    sm.from = r;
    sm.to = m.to;
    sm.topic = kProtocolTopic;
    const WireBuffer bytes = encode(m, cfg_.robots);
    sm.payload.assign(bytes.begin(), bytes.end());
    ++stats_.protocol_sent;
    if (outbox) {
      outbox->push_back(std::move(sm));
    } else {
      sm.sent = now;
      if (send_observer_) send_observer_(sm);
      bus_->send(sm, now);
    }
  }
}

void HammerheadsTeam::service(TimeUs now) {
  std::vector<Message> arrived;
  for (int k = 0; k < n_; ++k) {
    const auto r = static_cast<RobotId>(k);
    arrived.clear();
    bus_->receive(r, now, arrived);
    for (const Message& m : arrived) {
      if (m.topic == kProtocolTopic) {
        ++stats_.protocol_received;
        if (options_.style_2000) continue;
        const Decoded d = decode(m.payload.data(), m.payload.size(), cfg_);
        if (!d.ok()) {
          ++stats_.decode_rejected;
          continue;
        }
        Output out;
        nodes_[r].receive(d.message, now, out);
        handle(r, out, now, nullptr);
      } else if (auto c = decode_coordination(m)) {
        robots_[r].inbox.push_back(*c);
      } else {
        ++stats_.coordination_rejected;
      }
    }
  }
  if (options_.style_2000) return;
  for (int k = 0; k < n_; ++k) {
    Output out;
    nodes_[static_cast<std::size_t>(k)].tick(now, out);
    handle(static_cast<RobotId>(k), out, now, nullptr);
  }
  if (!injected_ && now >= options_.inject_double_role_at && n_ > 3) {
    NodeState s = nodes_[1].state();
    s.role = bh::role::forward;  // robot 3 holds the forward too: a forged breach
    nodes_[1] = Node(cfg_, s);
    injected_ = true;
  }
}

void HammerheadsTeam::check(TimeUs now) {
  if (!options_.monitor.enabled) return;
  std::array<RobotSample, kMaxRobots> samples{};
  for (int k = 0; k < n_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    samples[i].role = nodes_[i].role();
    samples[i].phase = nodes_[i].phase();
    samples[i].attempt = nodes_[i].attempt();
    samples[i].claims_ball = robots_[i].claims;
    samples[i].outranking_claim = robots_[i].outranking_claim;
  }
  monitor_.check(now, std::span<const RobotSample>(samples.data(), static_cast<std::size_t>(n_)));
}

void HammerheadsTeam::begin_tick(TimeUs now) {
  service(now);
  check(now);
}

ControlOutput HammerheadsTeam::control(RobotId r, const Perception& p) {
  Robot& robot = robots_.at(r);
  bh::RobotController& ctrl = *controllers_[r];
  // Messages the match delivered itself (begin_tick normally drained them already).
  for (const Message& m : p.inbox) {
    if (m.topic == kProtocolTopic) {
      if (options_.style_2000) continue;
      const Decoded d = decode(m.payload.data(), m.payload.size(), cfg_);
      if (!d.ok()) {
        ++stats_.decode_rejected;
        continue;
      }
      Output out;
      nodes_[r].receive(d.message, p.now, out);
      handle(r, out, p.now, nullptr);
    } else if (auto c = decode_coordination(m)) {
      robot.inbox.push_back(*c);
    } else {
      ++stats_.coordination_rejected;
    }
  }

  // Travel (odometry), and travel spent returning home as a field player: the wasted travel of VI.D.
  if (robot.have_odometry && !p.kickoff) {
    const double d = std::hypot(p.odometry.x - robot.last_odometry.x, p.odometry.y - robot.last_odometry.y);
    stats_.distance[r] += d;
    if (robot.last_state == bh::PlayState::return_home && bh::is_soccer_role(robot.last_role) &&
        robot.last_role != bh::role::goalie)
      stats_.return_distance[r] += d;
  }
  robot.last_odometry = p.odometry;
  robot.have_odometry = true;

  // Localisation: odometry corrected by sightings of the two goals (Monte Carlo; see localiser.hpp).
  Perception lp = p;
  if (options_.localise) {
    const bh::Pose odo{bh::Vec2(p.odometry.x, p.odometry.y), p.odometry.theta};
    if (p.kickoff || !robot.localised) {
      robot.localiser.reset(odo, odo);  // placed at a known spot
      robot.localised = true;
    }
    std::array<bh::LandmarkSighting, 2> seen;
    std::size_t nseen = 0;
    const double hl = p.field ? p.field->half_length() : FieldParams{}.half_length();
    if (p.own_goal) seen[nseen++] = {bh::Vec2(-hl, 0.0), p.own_goal->range, p.own_goal->bearing};
    if (p.opponent_goal) seen[nseen++] = {bh::Vec2(hl, 0.0), p.opponent_goal->range, p.opponent_goal->bearing};
    const bh::Pose est = robot.localiser.update(odo, std::span(seen.data(), nseen));
    lp.odometry = {est.position.x(), est.position.y(), est.heading};
  }
  robot.ball.update(lp);
  bh::Perception bp;
  bp.pose = {bh::Vec2(lp.odometry.x, lp.odometry.y), lp.odometry.theta};
  if (p.ball) {
    bp.ball.visible = true;
    bp.ball.range = p.ball->range;
    bp.ball.bearing = p.ball->bearing;
  } else if (robot.ball.known(p.now, kBallMemoryUs)) {
    bp.ball.remembered = true;
    bp.ball.last_world = bh::Vec2(robot.ball.x(), robot.ball.y());
    bp.ball.age_us = p.now - *robot.ball.seen_at();
  }
  bp.ball_in_scoop = p.ball_in_scoop;

  const RoleId role = role_of(r);
  const bh::ControlOutput out = ctrl.step(bp, role, robot.inbox, p.now);
  robot.inbox.clear();

  ControlOutput result;
  result.wheels = {out.drive.left, out.drive.right};
  for (const bh::CoordinationMessage& m : out.messages) {
    Message sm = encode_coordination(m);
    sm.to = kNoRobot;
    result.outbox.push_back(std::move(sm));
  }
  if (out.proposal && !options_.style_2000) {
    ++stats_.proposals;
    Output o;
    if (nodes_[r].initiate(*out.proposal, p.now, o) != Reject::none) ++stats_.proposals_refused;
    handle(r, o, p.now, &result.outbox);
  }

  robot.last_state = ctrl.play_state();
  robot.last_role = role;
  robot.claims = out.claims_ball;
  robot.outranking_claim = kNoRobot;
  if (robot.claims) {
    // The hierarchy (VI.B): a claim is forbidden while a current claim that outranks it is known.
    const bh::WorldModel& w = ctrl.world();
    for (RobotId j = 0; j < n_; ++j) {
      if (j == r || !w.claim_current(j)) continue;
      const RoleId other = w.teammate(j).claim_role;
      if (bh::outranks(other, role) || (other == role && j < r)) robot.outranking_claim = j;
    }
  }
  const RoleId now_role = role_of(r);
  if (now_role == bh::role::floater && bh::is_soccer_role(out.playing_as) && out.playing_as != bh::role::floater)
    robot.shown_role = std::string("floater");
  else
    robot.shown_role = std::string(bh::role_name(now_role));
  check(p.now);
  return result;
}

nlohmann::json HammerheadsTeam::report_json() const {
  using nlohmann::json;
  const MonitorReport& m = monitor_.report();
  json breaches = json::array();
  for (const Breach& b : m.breaches)
    breaches.push_back({{"kind", to_string(b.kind)}, {"time", static_cast<double>(b.at) * 1e-6},
                        {"robot", b.robot}, {"other", b.other == kNoRobot ? -1 : int{b.other}},
                        {"role", b.role == kNoRole ? -1 : int{b.role}}, {"what", b.describe()}});
  json roleless = json::array(), distance = json::array(), returning = json::array();
  for (int r = 0; r < n_; ++r) {
    roleless.push_back(m.roleless_seconds[static_cast<std::size_t>(r)]);
    distance.push_back(stats_.distance[static_cast<std::size_t>(r)]);
    returning.push_back(stats_.return_distance[static_cast<std::size_t>(r)]);
  }
  const bh::Features& f = options_.features;
  json chaos = nullptr;
  if (options_.chaos) chaos = json::parse(options_.chaos->to_json());
  json network = nullptr;
  if (const auto* cb = dynamic_cast<const ChaosBus*>(bus_.get())) {
    const fuzz::FaultStats& s = cb->network().stats();
    json dropped = json::object();
    for (std::size_t i = 1; i < fuzz::kDropReasonCount; ++i)
      dropped[fuzz::to_string(static_cast<fuzz::DropReason>(i))] = s.dropped[i];
    network = {{"sends", s.sends}, {"copies_delivered", s.copies_delivered}, {"duplicates", s.duplicates},
               {"dropped", dropped}, {"loss_fraction", s.sends ? static_cast<double>(s.total_dropped()) / static_cast<double>(s.sends) : 0.0}};
  }
  return json{
      {"style", options_.style_2000 ? "2000" : "2001"},
      {"variant", options_.style_2000 ? "none" : to_string(options_.variant)},
      {"policy", options_.style_2000 ? "none" : policy_name(options_.policy)},
      {"features",
       {{"teammate_avoidance", !options_.style_2000 && f.teammate_avoidance},
        {"hierarchical_avoidance", !options_.style_2000 && f.hierarchical_avoidance},
        {"ball_claiming", !options_.style_2000 && f.ball_claiming},
        {"goalie_support", !options_.style_2000 && f.goalie_support},
        {"offensive_support", !options_.style_2000 && f.offensive_support}}},
      {"chaos", chaos},
      {"network", network},
      {"monitor",
       {{"enabled", options_.monitor.enabled},
        {"stop_on_breach", options_.monitor.stop_on_breach},
        {"checks", m.checks},
        {"double_role_moments", m.double_role_moments},
        {"double_role_seconds", m.double_role_seconds},
        {"claim_breaches", m.claim_breaches},
        {"lock_breaches", m.lock_breaches},
        {"claim_overlap_moments", m.claim_overlap_moments},
        {"claim_overlap_seconds", m.claim_overlap_seconds},
        {"roleless_seconds", roleless},
        {"roleless_total", m.roleless_total()},
        {"longest_attempt_seconds", m.longest_attempt_seconds},
        {"stopped", monitor_.stop_requested()},
        {"breaches", breaches}}},
      {"wasted_travel", stats_.wasted_travel()},
      {"return_distance", returning},
      {"odometry_distance", distance},
      {"protocol",
       {{"sent", stats_.protocol_sent}, {"received", stats_.protocol_received},
        {"decode_rejected", stats_.decode_rejected}, {"node_rejected", stats_.node_rejected},
        {"coordination_rejected", stats_.coordination_rejected}, {"proposals", stats_.proposals},
        {"proposals_refused", stats_.proposals_refused}}},
  };
}

void register_hammerheads_teams(TeamRegistry& registry, std::shared_ptr<const HammerheadsOptions> options) {
  registry.add("hammerheads",
               "the 2001 CMU Hammerheads: real behaviours, collaboration and the role-swap protocol "
               "(--variant, --policy, --disable, --chaos)",
               [options](int size, std::uint64_t seed) -> std::unique_ptr<TeamController> {
                 return std::make_unique<HammerheadsTeam>(size, seed, *options);
               });
  registry.add("hammerheads-2000",
               "the 2000-style Hammerheads: the same robots and behaviours, no collaboration, no role "
               "swaps, a goalie, a halfback and two forwards",
               [options](int size, std::uint64_t seed) -> std::unique_ptr<TeamController> {
                 HammerheadsOptions o = *options;
                 o.style_2000 = true;
                 o.name = "hammerheads-2000";
                 o.inject_double_role_at = kNever;
                 return std::make_unique<HammerheadsTeam>(size, seed, o);
               });
}

bh::Features features_without(const std::string& list) {
  bh::Features f;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    if (item == "all") f = bh::Features{false, false, false, false, false};
    else if (item == "avoidance") f.teammate_avoidance = false;
    else if (item == "hierarchy") f.hierarchical_avoidance = false;
    else if (item == "claiming") f.ball_claiming = false;
    else if (item == "goalie-support") f.goalie_support = false;
    else if (item == "offensive-support") f.offensive_support = false;
    else
      throw std::invalid_argument("unknown feature '" + item +
                                  "' (known: avoidance, hierarchy, claiming, goalie-support, offensive-support, all)");
  }
  return f;
}

std::optional<Variant> parse_variant(const std::string& name) {
  for (Variant v : {Variant::hardened, Variant::paper_resend, Variant::paper_rollback})
    if (name == to_string(v)) return v;
  return std::nullopt;
}

const char* policy_name(bh::PolicyKind k) {
  switch (k) {
    case bh::PolicyKind::none: return "none";
    case bh::PolicyKind::case_based: return "case-based";
    case bh::PolicyKind::utility: return "utility";
    case bh::PolicyKind::cost: return "cost";
  }
  return "?";
}

std::optional<bh::PolicyKind> parse_policy(const std::string& name) {
  for (bh::PolicyKind k : {bh::PolicyKind::none, bh::PolicyKind::case_based, bh::PolicyKind::utility, bh::PolicyKind::cost})
    if (name == policy_name(k)) return k;
  return std::nullopt;
}

}  // namespace roleswap::sim
