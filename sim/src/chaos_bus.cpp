#include "roleswap/sim/chaos_bus.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "roleswap/hash.hpp"

namespace roleswap::sim {

const char* to_string(ChaosPreset p) {
  switch (p) {
    case ChaosPreset::none: return "none";
    case ChaosPreset::lossy: return "lossy";
    case ChaosPreset::hostile: return "hostile";
  }
  return "?";
}

std::optional<ChaosPreset> parse_chaos(std::string_view name) {
  if (name == "none") return ChaosPreset::none;
  if (name == "lossy") return ChaosPreset::lossy;
  if (name == "hostile") return ChaosPreset::hostile;
  return std::nullopt;
}

fuzz::FaultConfig chaos_config(ChaosPreset preset, int robots) {
  fuzz::FaultConfig c;
  c.robots = static_cast<std::uint8_t>(robots);
  switch (preset) {
    case ChaosPreset::none:  // a good wireless LAN: 1 ms + Exp(1 ms), FIFO, nothing lost
      c.min_delay_us = 1'000;
      c.mean_extra_delay_us = 1'000;
      c.max_delay_us = 50'000;
      break;
    case ChaosPreset::lossy:  // 20 % independent loss, 2 ms + Exp(10 ms) up to 250 ms, 5 % duplicates, reordering
      c.min_delay_us = 2'000;
      c.mean_extra_delay_us = 10'000;
      c.max_delay_us = 250'000;
      c.reorder = true;
      c.jitter_us = 10'000;
      c.loss = 0.20;
      c.dup = 0.05;
      c.dup_max_lag_us = 100'000;
      break;
    case ChaosPreset::hostile:
      // About 50 % loss in all (40 % independent, then Gilbert-Elliott bursts: 1/6 of the time in a bad
      // state losing 90 %: 1 - 0.6 * (1 - 0.15) = 0.49), 5 ms + Pareto(1.5)
      // with mean 20 ms up to 1 s, 20 % duplicates up to 300 ms late, reordering with 20 ms jitter,
      // and partitions (0.05 per second, mean 1 s, every Jepsen shape).
      c.min_delay_us = 5'000;
      c.mean_extra_delay_us = 20'000;
      c.tail = fuzz::LatencyTail::pareto;
      c.pareto_alpha = 1.5;
      c.max_delay_us = 1'000'000;
      c.reorder = true;
      c.jitter_us = 20'000;
      c.loss = 0.40;
      c.bursty = true;  // stationary pi_bad = 0.05 / (0.05 + 0.25) = 1/6
      c.p_good_to_bad = 0.05;
      c.p_bad_to_good = 0.25;
      c.loss_good = 0.0;
      c.loss_bad = 0.9;
      c.dup = 0.20;
      c.dup_max_lag_us = 300'000;
      c.partition_per_s = 0.05;
      c.partition_mean_us = 1'000'000;
      break;
  }
  return c;
}

fuzz::FaultConfig apply_overrides(fuzz::FaultConfig c, const ChaosOverrides& o) {
  if (o.loss) {
    if (!(*o.loss >= 0.0 && *o.loss <= 1.0)) throw std::invalid_argument("--loss must be in [0, 1]");
    c.loss = *o.loss;
    c.bursty = false;  // --loss P means exactly P
  }
  if (o.delay_ms) {
    const auto [lo, hi] = *o.delay_ms;
    if (!(lo >= 0 && hi >= lo && hi <= 10'000)) throw std::invalid_argument("--delay-ms needs 0 <= LO <= HI <= 10000");
    c.min_delay_us = static_cast<TimeUs>(std::llround(lo * 1000));
    c.mean_extra_delay_us = 0;
    c.reorder = hi > lo;
    c.jitter_us = static_cast<TimeUs>(std::llround((hi - lo) * 1000));
    c.max_delay_us = std::max<TimeUs>(c.min_delay_us, c.max_delay_us);
  }
  if (const std::string why = c.validate(); !why.empty()) throw std::invalid_argument("chaos: " + why);
  return c;
}

std::optional<std::pair<double, double>> parse_delay_range(std::string_view text) {
  const auto us = fuzz::parse_ms_range(text, 10'000);  // the fault model's one parser
  if (!us) return std::nullopt;
  return std::pair{static_cast<double>(us->first) / 1000.0, static_cast<double>(us->second) / 1000.0};
}

namespace {
fuzz::FaultConfig checked(const fuzz::FaultConfig& c, int team_size) {
  if (team_size < 2 || team_size > static_cast<int>(kMaxRobots) || c.robots != team_size)
    throw std::invalid_argument("chaos bus: the fault configuration's team size differs from the team's");
  return c;
}
bool later(const auto& a, const auto& b) { return a.arrival != b.arrival ? a.arrival > b.arrival : a.order > b.order; }
}  // namespace

ChaosBus::ChaosBus(int team_size, const fuzz::FaultConfig& config, std::uint64_t seed)
    : team_size_(team_size), net_(checked(config, team_size), seed), pending_(static_cast<std::size_t>(team_size)) {}

void ChaosBus::send(const Message& message, TimeUs now) {
  ++counters_.sent;
  Message m = message;
  m.sent = now;
  for (int r = 0; r < team_size_; ++r) {
    if (r == message.from) continue;
    if (message.to != kNoRobot && r != message.to) continue;
    const fuzz::SendVerdict v =
        net_.send(message.from, static_cast<RobotId>(r), now, message.payload.size() + message.topic.size());
    if (!v.delivered()) {
      ++counters_.dropped;
      continue;
    }
    auto& q = pending_[static_cast<std::size_t>(r)];
    for (std::uint8_t c = 0; c < v.copies; ++c) {
      // Never in the same tick it was sent (the order in which a tick's robots run must not matter).
      q.push_back({std::max(v.arrival[c], now + 1), next_order_++, m});
      std::push_heap(q.begin(), q.end(), [](const Pending& a, const Pending& b) { return later(a, b); });
    }
  }
}

void ChaosBus::receive(RobotId robot, TimeUs now, std::vector<Message>& inbox) {
  if (robot >= pending_.size()) return;
  auto& q = pending_[robot];
  auto cmp = [](const Pending& a, const Pending& b) { return later(a, b); };
  while (!q.empty() && q.front().arrival <= now) {
    std::pop_heap(q.begin(), q.end(), cmp);
    Pending p = std::move(q.back());
    q.pop_back();
    std::uint64_t h[4] = {static_cast<std::uint64_t>(p.arrival), robot, p.message.from,
                          stable_hash(p.message.payload.data(), p.message.payload.size())};
    digest_ = stable_hash(reinterpret_cast<const std::uint8_t*>(h), sizeof h) ^ (digest_ * 0x100000001B3ull);
    ++counters_.delivered;
    inbox.push_back(std::move(p.message));
  }
}

}  // namespace roleswap::sim
