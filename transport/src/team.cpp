#include "roleswap/transport/team.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "roleswap/wire.hpp"

namespace roleswap::transport {

TeamConfig paper_team(std::uint16_t team_id, std::uint8_t robots, Variant variant, bool pin_goalie) {
  TeamConfig cfg;
  cfg.team_id = team_id;
  cfg.robots = robots;
  cfg.roles = robots;
  cfg.variant = variant;
  cfg.initial = TeamConfig::identity_assignment(robots);
  if (pin_goalie) cfg.pinned_robot[0] = 0;
  return cfg;
}

Assignment random_proposal(const TeamConfig& cfg, const Assignment& current, SplitMix64& rng) {
  std::vector<RobotId> free_robots;
  std::vector<RoleId> free_roles;
  Assignment a;
  for (RoleId role = 0; role < cfg.roles; ++role) {
    const RobotId pin = cfg.pinned_robot[role];
    if (pin != kNoRobot)
      a[pin] = role;
    else
      free_roles.push_back(role);
  }
  for (RobotId r = 0; r < cfg.robots; ++r) {
    bool pinned = false;
    for (RoleId role = 0; role < cfg.roles; ++role) pinned = pinned || cfg.pinned_robot[role] == r;
    if (!pinned) free_robots.push_back(r);
  }
  // A few draws to find a proposal that changes something (there may be none, e.g. all pinned).
  for (int attempt = 0; attempt < 8; ++attempt) {
    std::vector<RobotId> order = free_robots;
    for (std::size_t i = order.size(); i > 1; --i)  // Fisher-Yates with our own generator
      std::swap(order[i - 1], order[static_cast<std::size_t>(rng.below(i))]);
    Assignment p = a;
    for (std::size_t k = 0; k < order.size(); ++k) p[order[k]] = k < free_roles.size() ? free_roles[k] : kNoRole;
    if (p != current || attempt == 7) return p;
  }
  return a;
}

namespace {
constexpr std::array<std::uint8_t, 4> kMagic = {'R', 'S', 'D', '2'};
// magic, team, robot, generation, incarnation, promised, last_decided, committed, crc
constexpr std::size_t kRecordSize = 4 + 2 + 1 + 4 + 2 + (4 + 2 + 1) * 2 + 1 + 4;  // = 32
static_assert(kRecordSize == 32);
using Record = std::array<std::uint8_t, kRecordSize>;

Record encode_record(const Durable& d, std::uint16_t team, RobotId self, std::uint32_t generation) {
  Record b{};
  std::size_t i = 0;
  auto put = [&](std::uint64_t v, int bytes) {
    for (int k = 0; k < bytes; ++k) b[i++] = static_cast<std::uint8_t>(v >> (8 * k));
  };
  for (auto c : kMagic) put(c, 1);
  put(team, 2);
  put(self, 1);
  put(generation, 4);
  put(d.incarnation, 2);
  for (const Attempt* a : {&d.promised, &d.last_decided}) {
    put(a->seq, 4);
    put(a->incarnation, 2);
    put(a->initiator, 1);
  }
  put(d.last_committed ? 1 : 0, 1);
  put(crc32c(b.data(), kRecordSize - 4), 4);
  return b;
}

enum class SlotState { empty, damaged, foreign, ok };

SlotState decode_record(const Record& b, std::uint16_t team, RobotId self, Durable& d, std::uint32_t& generation) {
  bool all_zero = true;
  for (auto c : b) all_zero = all_zero && c == 0;
  if (all_zero) return SlotState::empty;
  std::size_t i = 0;
  auto get = [&](int n) {
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= std::uint64_t{b[i++]} << (8 * k);
    return v;
  };
  for (auto c : kMagic)
    if (get(1) != c) return SlotState::damaged;
  i = kRecordSize - 4;
  if (static_cast<std::uint32_t>(get(4)) != crc32c(b.data(), kRecordSize - 4)) return SlotState::damaged;
  i = 4;
  if (get(2) != team || get(1) != self) return SlotState::foreign;
  generation = static_cast<std::uint32_t>(get(4));
  d.incarnation = static_cast<std::uint16_t>(get(2));
  for (Attempt* a : {&d.promised, &d.last_decided}) {
    a->seq = static_cast<std::uint32_t>(get(4));
    a->incarnation = static_cast<std::uint16_t>(get(2));
    a->initiator = static_cast<RobotId>(get(1));
  }
  d.last_committed = get(1) != 0;
  return SlotState::ok;
}
}  // namespace

DurableFile::DurableFile(std::filesystem::path dir, std::uint16_t team, RobotId self, bool sync)
    : path_(dir / ("robot-" + std::to_string(team) + "-" + std::to_string(self) + ".state")),
      team_(team), self_(self), sync_(sync) {}

DurableFile::~DurableFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<Durable> DurableFile::load() {
  std::ifstream in(path_, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto fail = [&](const char* why) {
    return std::runtime_error("durable state " + path_.string() + ": " + why);
  };
  if (bytes.size() != 2 * kRecordSize) throw fail("wrong size (not a roleswap state file?)");
  std::optional<Durable> best;
  std::uint32_t best_generation = 0;
  bool foreign = false;
  for (std::size_t slot = 0; slot < 2; ++slot) {
    Record r{};
    std::memcpy(r.data(), bytes.data() + slot * kRecordSize, kRecordSize);
    Durable d;
    std::uint32_t generation = 0;
    const SlotState st = decode_record(r, team_, self_, d, generation);
    foreign = foreign || st == SlotState::foreign;
    if (st == SlotState::ok && (!best || generation > best_generation)) {
      best = d;
      best_generation = generation;
    }
  }
  if (foreign) throw fail("belongs to another robot");
  if (!best) throw fail("no valid record (damaged)");
  generation_ = best_generation;  // the next store goes to the other slot
  return best;
}

void DurableFile::open_for_writing() {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open " + path_.string() + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) == 0 && st.st_size < static_cast<off_t>(2 * kRecordSize)) {
    const Record zero{};
    if (::pwrite(fd_, zero.data(), kRecordSize, 0) != static_cast<ssize_t>(kRecordSize) ||
        ::pwrite(fd_, zero.data(), kRecordSize, kRecordSize) != static_cast<ssize_t>(kRecordSize))
      throw std::runtime_error("cannot initialise " + path_.string() + ": " + std::strerror(errno));
  }
}

void DurableFile::store(const Durable& d) {
  if (fd_ < 0) open_for_writing();
  ++generation_;
  const Record b = encode_record(d, team_, self_, generation_);
  const auto offset = static_cast<off_t>((generation_ % 2) * kRecordSize);
  const bool ok = ::pwrite(fd_, b.data(), b.size(), offset) == static_cast<ssize_t>(b.size()) &&
                  (!sync_ || ::fdatasync(fd_) == 0);
  if (!ok) throw std::runtime_error("cannot store " + path_.string() + ": " + std::strerror(errno));
}

}  // namespace roleswap::transport
