#include "roleswap/sim/controller.hpp"

#include <algorithm>
#include <stdexcept>

#include "roleswap/sim/teams.hpp"

namespace roleswap::sim {

PerfectBus::PerfectBus(int team_size)
    : team_size_(team_size), pending_(static_cast<std::size_t>(std::max(team_size, 0))) {}

void PerfectBus::send(const Message& message, TimeUs now) {
  ++counters_.sent;
  Message m = message;
  m.sent = now;
  for (int r = 0; r < team_size_; ++r) {
    if (r == message.from) continue;
    if (message.to != kNoRobot && r != message.to) continue;
    pending_[static_cast<std::size_t>(r)].push_back(m);
  }
}

void PerfectBus::receive(RobotId robot, TimeUs now, std::vector<Message>& inbox) {
  if (robot >= pending_.size()) return;
  auto& q = pending_[robot];
  // Messages sent at `now` wait for the next tick, so that the order in which robots of one tick
  // are controlled does not matter.
  auto due_end = std::stable_partition(q.begin(), q.end(), [now](const Message& m) { return m.sent < now; });
  counters_.delivered += static_cast<std::uint64_t>(due_end - q.begin());
  inbox.insert(inbox.end(), std::make_move_iterator(q.begin()), std::make_move_iterator(due_end));
  q.erase(q.begin(), due_end);
}

Team::Team(std::string name, std::vector<std::unique_ptr<RobotController>> robots,
           std::unique_ptr<MessageBus> bus)
    : name_(std::move(name)), robots_(std::move(robots)), bus_(std::move(bus)) {
  if (robots_.empty()) throw std::invalid_argument("a team needs at least one robot");
  for (const auto& r : robots_)
    if (!r) throw std::invalid_argument("null robot controller");
  if (!bus_) bus_ = std::make_unique<PerfectBus>(size());
}

ControlOutput Team::control(RobotId robot, const Perception& perception) {
  return robots_.at(robot)->control(perception);
}

std::string Team::role(RobotId robot) const { return robots_.at(robot)->role(); }

TeamRegistry::TeamRegistry() {
  add("chase", "every robot chases the ball and pushes it at the opponents' goal",
      [](int size, std::uint64_t) { return make_chase_team(size); });
  add("basic", "individual roles, no collaboration (2000 style): a goalie, the others chase",
      [](int size, std::uint64_t) { return make_basic_team(size); });
  add("idle", "robots stand still", [](int size, std::uint64_t) { return make_idle_team(size); });
}

TeamRegistry& TeamRegistry::instance() {
  static TeamRegistry registry;
  return registry;
}

void TeamRegistry::add(const std::string& name, std::string description, TeamFactory factory) {
  if (name.empty() || !factory) throw std::invalid_argument("team needs a name and a factory");
  for (auto& e : entries_)
    if (e.name == name) {
      e.description = std::move(description);
      e.factory = std::move(factory);
      return;
    }
  entries_.push_back({name, std::move(description), std::move(factory)});
}

bool TeamRegistry::contains(const std::string& name) const {
  return std::any_of(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.name == name; });
}

std::unique_ptr<TeamController> TeamRegistry::make(const std::string& name, int size,
                                                   std::uint64_t seed) const {
  for (const auto& e : entries_)
    if (e.name == name) {
      auto team = e.factory(size, seed);
      if (!team || team->size() != size)
        throw std::runtime_error("team factory '" + name + "' did not build " + std::to_string(size) + " robots");
      return team;
    }
  std::string known;
  for (const auto& e : entries_) known += (known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown team '" + name + "' (known: " + known + ")");
}

std::vector<std::pair<std::string, std::string>> TeamRegistry::list() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& e : entries_) out.emplace_back(e.name, e.description);
  return out;
}

}  // namespace roleswap::sim
