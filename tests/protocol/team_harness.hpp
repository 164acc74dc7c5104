// A test team: N real nodes over an in-memory network whose deliveries, losses, duplicates, timer
// firings and crashes the test chooses one by one. It checks exclusive roles (S1) after every step.
#pragma once

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "roleswap/roleswap.hpp"

namespace roleswap::testing {

struct Sent {
  Message msg;
  std::uint64_t id;  // send order, for readable failure messages
};

class TestTeam {
 public:
  explicit TestTeam(TeamConfig cfg, std::uint64_t seed = 1) : cfg_(cfg) {
    for (RobotId r = 0; r < cfg_.robots; ++r) {
      nodes_.emplace_back(cfg_, r, seed + r);
      durable_.push_back(nodes_.back().durable());
    }
    events_.resize(cfg_.robots);
  }
  TestTeam(const TestTeam&) = delete;
  TestTeam& operator=(const TestTeam&) = delete;

  const TeamConfig& config() const { return cfg_; }
  Node& node(RobotId r) { return nodes_[r]; }
  const std::vector<Sent>& in_flight() const { return net_; }
  TimeUs now() const { return now_; }
  void advance(TimeUs dt) { now_ += dt; }
  std::vector<Event>& events(RobotId r) { return events_[r]; }

  Reject initiate(RobotId r, const Assignment& proposal) {
    Output out;
    const Reject why = nodes_[r].initiate(proposal, now_, out);
    absorb(r, out);
    return why;
  }

  /// Delivers in-flight message number `i` (and removes it from the network).
  void deliver(std::size_t i) {
    const Message m = net_.at(i).msg;
    net_.erase(net_.begin() + static_cast<std::ptrdiff_t>(i));
    Output out;
    nodes_[m.to].receive(m, now_, out);
    absorb(m.to, out);
  }
  void drop(std::size_t i) { net_.erase(net_.begin() + static_cast<std::ptrdiff_t>(i)); }
  void duplicate(std::size_t i) { net_.push_back({net_.at(i).msg, next_id_++}); }

  /// Index of the first in-flight message matching, or -1.
  template <class Pred>
  long find(Pred pred) const {
    for (std::size_t i = 0; i < net_.size(); ++i)
      if (pred(net_[i].msg)) return static_cast<long>(i);
    return -1;
  }
  long find(MsgType type, RobotId from, RobotId to) const {
    return find([&](const Message& m) { return m.type == type && m.from == from && m.to == to; });
  }
  /// A copy of the first in-flight message of that type between those robots (it must exist).
  Message copy_of(MsgType type, RobotId from, RobotId to) const {
    const long i = find(type, from, to);
    if (i < 0) throw std::logic_error(std::string("no such message in flight: ") + to_string(type));
    return net_[static_cast<std::size_t>(i)].msg;
  }
  /// Hands a message straight to its receiver, as if it arrived now.
  void inject(const Message& m) {
    Output out;
    nodes_[m.to].receive(m, now_, out);
    absorb(m.to, out);
  }
  /// Drops every in-flight message matching.
  template <class Pred>
  int drop_all(Pred pred) {
    int n = 0;
    for (std::size_t i = net_.size(); i-- > 0;)
      if (pred(net_[i].msg)) {
        drop(i);
        ++n;
      }
    return n;
  }

  /// Delivers everything in send order until the network is empty; returns the number of "rounds"
  /// (a round delivers every message that was in flight when it began).
  int deliver_rounds(int max_rounds = 1000) {
    int rounds = 0;
    while (!net_.empty() && rounds < max_rounds) {
      const std::size_t n = net_.size();
      for (std::size_t k = 0; k < n; ++k) deliver(0);
      ++rounds;
    }
    return rounds;
  }

  /// Fires robot r's timer (advancing time to its deadline if it lies ahead).
  bool fire_timer(RobotId r) {
    const TimeUs d = nodes_[r].deadline();
    if (d == kNever) return false;
    if (d > now_) now_ = d;
    Output out;
    nodes_[r].tick(now_, out);
    absorb(r, out);
    return true;
  }

  /// Runs the team until quiet: delivers everything, then fires the earliest timer; repeats.
  void run_until_quiet(int max_steps = 100000) {
    for (int step = 0; step < max_steps; ++step) {
      if (!net_.empty()) {
        deliver(0);
        continue;
      }
      RobotId earliest = kNoRobot;
      for (RobotId r = 0; r < cfg_.robots; ++r)
        if (nodes_[r].deadline() != kNever &&
            (earliest == kNoRobot || nodes_[r].deadline() < nodes_[earliest].deadline()))
          earliest = r;
      if (earliest == kNoRobot) return;
      fire_timer(earliest);
    }
  }

  /// Crash: the robot loses its volatile state; the network keeps what was in flight.
  void crash_and_restart(RobotId r, std::uint64_t seed = 99) {
    nodes_[r] = Node::restarted(cfg_, r, durable_[r], seed, now_);
    durable_[r] = nodes_[r].durable();
  }

  Assignment holdings() const {
    Assignment a;
    for (RobotId r = 0; r < cfg_.robots; ++r) a[r] = nodes_[r].role();
    return a;
  }
  /// S1: no role is held by two robots (and pins hold).
  bool exclusive() const {
    return check_assignment(cfg_, holdings(), /*require_complete=*/false) == AssignmentError::ok;
  }
  bool any_locked() const {
    for (const Node& n : nodes_)
      if (n.phase() != Phase::idle) return true;
    return false;
  }
  int count(RobotId r, EventKind kind) const {
    return static_cast<int>(std::count_if(events_[r].begin(), events_[r].end(),
                                          [&](const Event& e) { return e.kind == kind; }));
  }
  int count_all(EventKind kind) const {
    int n = 0;
    for (RobotId r = 0; r < cfg_.robots; ++r) n += count(r, kind);
    return n;
  }
  int rejected(RobotId r, Reject why) const {
    return static_cast<int>(std::count_if(events_[r].begin(), events_[r].end(), [&](const Event& e) {
      return e.kind == EventKind::message_rejected && e.detail == static_cast<std::uint8_t>(why);
    }));
  }
  /// Set whenever a step left two robots holding one role.
  bool ever_shared() const { return ever_shared_; }
  std::uint64_t overflowed() const { return overflowed_; }

 private:
  void absorb(RobotId r, const Output& out) {
    if (out.persist) durable_[r] = nodes_[r].durable();
    for (const Message& m : out.messages) net_.push_back({m, next_id_++});
    for (const Event& e : out.events) events_[r].push_back(e);
    if (out.messages.size() == Output::kMaxMessages || out.events.size() == Output::kMaxEvents) ++overflowed_;
    if (!exclusive()) ever_shared_ = true;
  }

  TeamConfig cfg_;
  std::vector<Node> nodes_;
  std::vector<Durable> durable_;
  std::vector<std::vector<Event>> events_;
  std::vector<Sent> net_;
  std::uint64_t next_id_ = 0;
  TimeUs now_ = 0;
  bool ever_shared_ = false;
  std::uint64_t overflowed_ = 0;
};

/// The paper's swap of section VII.B with the identity start (goalie 0, halfback 1, floater 2,
/// forward 3): the halfback becomes forward, the forward floater, the floater halfback.
inline Assignment paper_swap() {
  Assignment a;
  a[0] = 0;
  a[1] = 3;
  a[2] = 1;
  a[3] = 2;
  return a;
}

inline TeamConfig four_robots(Variant v = Variant::hardened) {
  TeamConfig cfg;
  cfg.variant = v;
  cfg.pinned_robot[0] = 0;  // the goalie stays the goalie
  return cfg;
}

}  // namespace roleswap::testing
