#include "roleswap/transport/monitor.hpp"

#include <algorithm>
#include <chrono>

#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/driver.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/qos.hpp"

namespace roleswap::transport {

bool ConflictChecker::observe(const Announcement& a, std::int64_t stamp_ns) {
  auto& entries = by_robot_[a.robot];
  for (const Entry& e : entries)
    if (!e.departure && e.incarnation == a.incarnation && e.counter == a.counter) {
      ++duplicates_;
      return false;
    }
  entries.push_back(Entry{a.incarnation, a.counter, stamp_ns, a.leaving ? kNoRole : a.role, a.attempt, false,
                          a.leaving, a.role});
  ++observed_;
  seen_ |= static_cast<std::uint16_t>(1u << a.robot);
  return true;
}

void ConflictChecker::departed(RobotId r, std::int64_t stamp_ns) {
  by_robot_[r].push_back(Entry{0, 0, stamp_ns, kNoRole, Attempt{}, true});
}

namespace {
struct Segment {
  RobotId robot;
  RoleId role;
  std::int64_t start, end;  // end = INT64_MAX: open
  Attempt attempt;
};
}  // namespace

std::vector<Conflict> ConflictChecker::conflicts(std::int64_t now_ns) const {
  constexpr std::int64_t kOpen = INT64_MAX;
  std::vector<Segment> segments;
  for (const auto& [robot, raw] : by_robot_) {
    // Announcements in the robot's own order; a departure sits at its time, after anything older.
    std::vector<Entry> es;
    for (const Entry& e : raw)
      if (!e.departure) es.push_back(e);
    std::sort(es.begin(), es.end(), [](const Entry& a, const Entry& b) {
      return a.incarnation != b.incarnation ? a.incarnation < b.incarnation : a.counter < b.counter;
    });
    std::vector<std::int64_t> departures;
    for (const Entry& e : raw)
      if (e.departure) departures.push_back(e.stamp_ns);
    for (std::size_t i = 0; i < es.size(); ++i) {
      if (es[i].role == kNoRole) continue;
      std::int64_t end = i + 1 < es.size() ? es[i + 1].stamp_ns : kOpen;
      for (std::int64_t d : departures)
        if (d >= es[i].stamp_ns && d < end) end = d;
      segments.push_back(Segment{robot, es[i].role, es[i].stamp_ns, end, es[i].attempt});
    }
  }
  // Per role, by start time: a segment can only overlap the ones that start before it ends.
  std::sort(segments.begin(), segments.end(), [](const Segment& a, const Segment& b) {
    return a.role != b.role ? a.role < b.role : a.start < b.start;
  });
  std::vector<Conflict> out;
  for (std::size_t i = 0; i < segments.size(); ++i)
    for (std::size_t j = i + 1; j < segments.size(); ++j) {
      const Segment& a = segments[i];
      const Segment& b = segments[j];
      if (b.role != a.role || b.start >= a.end) break;
      if (a.robot == b.robot) continue;
      const std::int64_t start = b.start;
      const std::int64_t end = std::min(a.end, b.end);
      if (start >= end || start > now_ns) continue;
      const Segment& first = a.robot < b.robot ? a : b;
      const Segment& second = a.robot < b.robot ? b : a;
      out.push_back(Conflict{a.role, first.robot, second.robot, start, end == kOpen ? -1 : end, first.attempt,
                             second.attempt});
    }
  std::sort(out.begin(), out.end(), [](const Conflict& a, const Conflict& b) { return a.start_ns < b.start_ns; });
  return out;
}

std::vector<RoleId> ConflictChecker::current_roles(bool before_leaving) const {
  std::vector<RoleId> roles(cfg_.robots, kNoRole);
  for (const auto& [robot, raw] : by_robot_) {
    const Entry* latest = nullptr;
    for (const Entry& e : raw)
      if (!e.departure && (!latest || e.incarnation > latest->incarnation ||
                           (e.incarnation == latest->incarnation && e.counter > latest->counter)))
        latest = &e;
    if (!latest) continue;
    bool gone = false;
    for (const Entry& e : raw) gone = gone || (e.departure && e.stamp_ns >= latest->stamp_ns);
    if (robot >= roles.size()) continue;
    if (before_leaving && latest->leaving)
      roles[robot] = latest->held_before_leaving;  // its writer went away after it said goodbye
    else if (!gone)
      roles[robot] = latest->role;
  }
  return roles;
}

static nlohmann::json attempt_json(const Attempt& a) {
  if (!a.valid()) return nullptr;
  return {{"seq", a.seq}, {"incarnation", a.incarnation}, {"initiator", a.initiator}};
}

nlohmann::json to_json(const Conflict& c, std::int64_t origin_ns) {
  return {{"role", c.role},
          {"robots", {c.first, c.second}},
          {"start_ms", static_cast<double>(c.start_ns - origin_ns) / 1e6},
          {"end_ms", c.end_ns < 0 ? nlohmann::json(nullptr) : nlohmann::json(static_cast<double>(c.end_ns - origin_ns) / 1e6)},
          {"duration_us", c.end_ns < 0 ? nlohmann::json(nullptr) : nlohmann::json((c.end_ns - c.start_ns) / 1000)},
          {"attempts", {attempt_json(c.first_attempt), attempt_json(c.second_attempt)}}};
}

namespace {
std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
constexpr dds_attach_t kTokenData = 1;
constexpr dds_attach_t kTokenStop = 2;
}  // namespace

struct Monitor::Impl {
  MonitorOptions opt;
  ConflictChecker checker;
  ReasonCounts rejected;
  std::int64_t origin_ns = 0;
  std::int64_t last_ns = 0;
  std::size_t reported = 0;
  dds::Participant participant;
  dds::Entity subscriber, topic, reader, condition;
  dds::GuardCondition stop;
  dds::WaitSet waitset;

  explicit Impl(MonitorOptions o)
      : opt(std::move(o)), checker(opt.team), participant(opt.domain_id, compose_config(opt.dds_config, opt.dds_config_add)),
        stop(participant), waitset(participant) {
    if (const char* why = check_config(opt.team)) throw std::runtime_error(std::string("team configuration: ") + why);
    subscriber = dds::make_subscriber(participant, dds::Qos().partition(team_partition(opt.team.team_id)));
    topic = dds::make_topic(participant, roleswap_dds_RoleAnnouncement_desc, kRoleTopic);
    reader = dds::make_reader(subscriber, topic, qos::role_reader());
    condition = dds::make_read_condition(reader);
    waitset.attach(condition.get(), kTokenData);
    waitset.attach(stop.get(), kTokenStop);
  }

  void log(const std::string& s) const {
    if (opt.log) opt.log(s);
  }

  void take() {
    for (;;) {
      dds::Taken<RoleAnnouncementSample> batch(reader.get());
      for (std::size_t i = 0; i < batch.size(); ++i) {
        const dds_sample_info_t& info = batch.info(i);
        if (!batch.valid(i)) {
          // Disposed or no writers left (the robot's process ended, or its lease expired).
          if (info.instance_state != DDS_IST_ALIVE) {
            const auto& s = batch[i];  // key field is valid in invalid samples
            if (s.robot < opt.team.robots) checker.departed(s.robot, info.source_timestamp);
          }
          continue;
        }
        Announcement a;
        const AnnouncementError e = from_sample(batch[i], opt.team, a);
        if (e != AnnouncementError::ok) {
          ++rejected[to_string(e)];
          continue;
        }
        if (checker.observe(a, info.source_timestamp))
          log("robot " + std::to_string(a.robot) + " (incarnation " + std::to_string(a.incarnation) + ") " +
              (a.leaving ? std::string("leaves") : a.role == kNoRole ? std::string("holds no role")
                                                                    : "holds role " + std::to_string(a.role)));
      }
      if (batch.size() < 64) break;
    }
  }

  // Conflicts are logged as they are found, checked at most once a second (the check is over the
  // whole run so far).
  void report_new_conflicts() {
    const auto cs = checker.conflicts(INT64_MAX);
    for (; reported < cs.size(); ++reported)
      log("CONFLICT: robots " + std::to_string(cs[reported].first) + " and " + std::to_string(cs[reported].second) +
          " both hold role " + std::to_string(cs[reported].role));
  }

  void run() {
    origin_ns = wall_ns();
    const std::int64_t end = opt.run_for_us < 0 ? INT64_MAX : origin_ns + opt.run_for_us * 1000;
    std::int64_t next_check = origin_ns + 1'000'000'000;
    std::uint64_t checked_at = 0;
    for (;;) {
      const std::int64_t now = wall_ns();
      if (stop.triggered() || now >= end) break;
      const std::int64_t wake = std::min(end, next_check);
      waitset.wait(wake - now);
      take();
      if (wall_ns() >= next_check) {
        if (checker.observed() != checked_at) report_new_conflicts();
        checked_at = checker.observed();
        next_check = wall_ns() + 1'000'000'000;
      }
    }
    take();
    report_new_conflicts();
    last_ns = wall_ns();
  }

  nlohmann::json report() const {
    const auto cs = checker.conflicts(last_ns);
    nlohmann::json details = nlohmann::json::array();
    for (const Conflict& c : cs) details.push_back(to_json(c, origin_ns));
    auto roles_json = [](const std::vector<RoleId>& rs) {
      nlohmann::json out = nlohmann::json::array();
      for (RoleId r : rs) out.push_back(r == kNoRole ? nlohmann::json(nullptr) : nlohmann::json(r));
      return out;
    };
    std::vector<int> seen;
    for (RobotId r = 0; r < opt.team.robots; ++r)
      if (checker.robots_seen() & (1u << r)) seen.push_back(r);
    return {{"team", opt.team.team_id},
            {"robots", opt.team.robots},
            {"seconds", static_cast<double>(last_ns - origin_ns) / 1e9},
            {"announcements", checker.observed()},
            {"duplicates", checker.duplicates()},
            {"rejected", rejected},
            {"robots_seen", seen},
            {"final_roles", roles_json(checker.current_roles(false))},
            {"roles_before_leaving", roles_json(checker.current_roles(true))},
            {"conflicts", cs.size()},
            {"details", details},
            {"cpu_seconds", cpu_seconds()},
            {"max_rss_kb", max_rss_kb()}};
  }
};

Monitor::Monitor(MonitorOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Monitor::~Monitor() = default;
void Monitor::run() { impl_->run(); }
void Monitor::request_stop() { impl_->stop.trigger(); }
nlohmann::json Monitor::report() const { return impl_->report(); }

}  // namespace roleswap::transport
