// A fault injector for outgoing protocol messages: drops, delays, duplicates and reorders them from
// a seed, so that the faults the model checker and the fuzzer explore can be replayed on real DDS.
// Pure logic (no DDS, no clock): the driver submits each message with the current time and sends
// what falls due; with no faults configured every message is due at once, in order.
//
// Every decision is the project's one fault model's (roleswap::faults, FaultyNetwork::send, one
// random stream per directed link); this decorator only translates its options into a FaultConfig
// and holds the copies until they fall due.
#pragma once

#include <cstdint>
#include <queue>
#include <stdexcept>
#include <string>
#include <vector>

#include "roleswap/fuzz/fault_model.hpp"
#include "roleswap/message.hpp"
#include "roleswap/types.hpp"
#include "roleswap/wire.hpp"

namespace roleswap::transport {

struct ChaosOptions {
  double loss = 0.0;        ///< probability that a message (per receiver) is dropped
  double duplicate = 0.0;   ///< probability that a message is sent twice (each copy delayed on its own)
  double reorder = 0.0;     ///< probability that a message is held back so that later ones overtake it
  TimeUs delay_min_us = 0;  ///< every copy is delayed in [min, max]
  TimeUs delay_max_us = 0;
  bool active() const { return loss > 0 || duplicate > 0 || reorder > 0 || delay_max_us > 0; }
  /// Why the options are unusable, or nullptr.
  const char* check() const {
    auto prob = [](double p) { return p >= 0.0 && p <= 1.0; };
    if (!prob(loss) || !prob(duplicate) || !prob(reorder)) return "probabilities must be in [0, 1]";
    if (delay_min_us < 0 || delay_max_us < delay_min_us) return "bad delay range";
    if (delay_max_us > 60'000'000) return "delays must be at most 60 s";
    return nullptr;
  }
  /// The fault model's configuration for these options: independent loss, uniform latency in
  /// [min, max] (minimum plus jitter, copies may overtake), one late copy, and held-back messages.
  fuzz::FaultConfig fault_config(std::uint64_t seed) const {
    fuzz::FaultConfig c;
    c.seed = seed;
    c.robots = kMaxRobots;  // any teammate id the core may address
    c.min_delay_us = delay_min_us;
    c.mean_extra_delay_us = 0;
    c.max_delay_us = delay_max_us > delay_min_us ? delay_max_us : delay_min_us;
    c.reorder = true;  // copies are delayed independently, as on a real network
    c.jitter_us = delay_max_us - delay_min_us;
    c.loss = loss;
    c.dup = duplicate;
    c.dup_max_lag_us = delay_max_us - delay_min_us;
    c.hold_back = reorder;
    c.hold_back_us = 2 * (delay_max_us > 1000 ? delay_max_us : 1000);
    return c;
  }
};

struct ChaosStats {
  std::uint64_t submitted = 0;
  std::uint64_t dropped = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t reordered = 0;
  std::uint64_t delayed = 0;  ///< copies sent later than submitted
};

class Chaos {
 public:
  Chaos(const ChaosOptions& options, std::uint64_t seed) : opt_(options), net_(checked(options).fault_config(seed)) {}

  /// A message the core wants sent at `now`.
  void submit(const Message& m, TimeUs now) {
    ++stats_.submitted;
    if (!opt_.active()) return push(m, now);
    const fuzz::SendVerdict v = net_.send(m.from, m.to, now, kWireSize);
    if (!v.delivered()) {
      ++stats_.dropped;
      return;
    }
    // The fault model may replay a packet up to three times; this decorator's contract is "sent
    // twice", so only the first replay is kept, and no copy comes later than the maximum delay
    // (plus the hold-back of a reordered message).
    const int copies = v.copies > 1 ? 2 : 1;
    if (copies == 2) ++stats_.duplicated;
    if (v.held_back) ++stats_.reordered;
    const TimeUs latest = now + opt_.delay_max_us + (v.held_back ? net_.config().hold_back_us : 0);
    for (int c = 0; c < copies; ++c) {
      const TimeUs due = v.arrival[static_cast<std::size_t>(c)] < latest ? v.arrival[static_cast<std::size_t>(c)] : latest;
      if (due > now) ++stats_.delayed;
      push(m, due);
    }
  }

  /// Appends the messages due at `now` to `out`, earliest first (submission order among equals).
  void take_due(TimeUs now, std::vector<Message>& out) {
    while (!queue_.empty() && queue_.top().due <= now) {
      out.push_back(queue_.top().message);
      queue_.pop();
    }
  }

  /// When the next message falls due, or kNever.
  TimeUs next_due() const { return queue_.empty() ? kNever : queue_.top().due; }
  std::size_t pending() const { return queue_.size(); }
  const ChaosStats& stats() const { return stats_; }
  const ChaosOptions& options() const { return opt_; }
  /// The fault model underneath (its own counters by drop reason, the configuration it runs).
  const fuzz::FaultyNetwork& fault_model() const { return net_; }

 private:
  struct Scheduled {
    TimeUs due;
    std::uint64_t order;
    Message message;
    bool operator>(const Scheduled& o) const { return due != o.due ? due > o.due : order > o.order; }
  };

  static const ChaosOptions& checked(const ChaosOptions& o) {
    if (const char* why = o.check()) throw std::invalid_argument(std::string("chaos: ") + why);
    return o;
  }
  void push(const Message& m, TimeUs due) { queue_.push(Scheduled{due, next_order_++, m}); }

  ChaosOptions opt_;
  fuzz::FaultyNetwork net_;
  ChaosStats stats_;
  std::uint64_t next_order_ = 0;
  std::priority_queue<Scheduled, std::vector<Scheduled>, std::greater<Scheduled>> queue_;
};

}  // namespace roleswap::transport
