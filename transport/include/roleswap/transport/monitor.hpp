// Checking exclusive roles across processes: the monitor listens to a team's role announcements
// and reports every interval in which two robots announced the same role.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "roleswap/config.hpp"
#include "roleswap/transport/codec.hpp"

namespace roleswap::transport {

/// Two robots holding one role over [start_ns, end_ns) (end_ns = -1: still at the end of the run).
struct Conflict {
  RoleId role = kNoRole;
  RobotId first = kNoRobot, second = kNoRobot;
  std::int64_t start_ns = 0, end_ns = -1;
  Attempt first_attempt{}, second_attempt{};  ///< the attempts during which each took the role
};

/// Pure logic, no DDS. Announcements are ordered per robot by (incarnation, counter) and placed on
/// one timeline by their source timestamps (the writers' clocks: exact on one host, as good as the
/// clock synchronisation across hosts). A robot holds the role of its latest announcement until its
/// next one, its departure (writer gone) or the end of the run.
class ConflictChecker {
 public:
  explicit ConflictChecker(const TeamConfig& cfg) : cfg_(cfg) {}
  /// Duplicates (same robot, incarnation and counter) are ignored; returns false for them.
  bool observe(const Announcement& a, std::int64_t stamp_ns);
  /// Robot `r`'s writer is gone (process ended, lease expired) at `stamp_ns`.
  void departed(RobotId r, std::int64_t stamp_ns);
  /// Every conflict up to `now_ns` (intervals still open end at -1).
  std::vector<Conflict> conflicts(std::int64_t now_ns) const;
  /// The role each robot holds according to its latest announcement (kNoRole if none/left). With
  /// `before_leaving`, a robot that announced it is leaving counts with the role it held before.
  std::vector<RoleId> current_roles(bool before_leaving = false) const;
  std::uint64_t observed() const { return observed_; }
  std::uint64_t duplicates() const { return duplicates_; }
  std::uint16_t robots_seen() const { return seen_; }

 private:
  struct Entry {
    std::uint16_t incarnation;
    std::uint32_t counter;
    std::int64_t stamp_ns;
    RoleId role;
    Attempt attempt;
    bool departure;
    bool leaving = false;
    RoleId held_before_leaving = kNoRole;
  };
  TeamConfig cfg_;
  std::map<RobotId, std::vector<Entry>> by_robot_;
  std::uint64_t observed_ = 0, duplicates_ = 0;
  std::uint16_t seen_ = 0;
};

nlohmann::json to_json(const Conflict& c, std::int64_t origin_ns);

struct MonitorOptions {
  TeamConfig team{};
  std::uint32_t domain_id = 0;
  std::string dds_config;
  std::vector<std::string> dds_config_add;  ///< fragments added to it (compose_config)
  std::int64_t run_for_us = -1;  ///< -1: until stopped
  std::function<void(const std::string&)> log;
};

/// The DDS side: a reader on the team's announcements feeding a ConflictChecker.
class Monitor {
 public:
  explicit Monitor(MonitorOptions options);
  ~Monitor();
  void run();
  void request_stop();
  nlohmann::json report() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace roleswap::transport
