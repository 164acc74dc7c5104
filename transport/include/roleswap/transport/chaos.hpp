// A fault injector for outgoing protocol messages: drops, delays, duplicates and reorders them from
// a seed, so that the faults the model checker and the fuzzer explore can be replayed on real DDS.
// Pure logic (no DDS, no clock): the driver submits each message with the current time and sends
// what falls due; with no faults configured every message is due at once, in order.
#pragma once

#include <cstdint>
#include <queue>
#include <vector>

#include "roleswap/message.hpp"
#include "roleswap/rng.hpp"
#include "roleswap/types.hpp"

namespace roleswap::transport {

struct ChaosOptions {
  double loss = 0.0;        ///< probability that a message (per receiver) is dropped
  double duplicate = 0.0;   ///< probability that a message is sent twice (each copy delayed on its own)
  double reorder = 0.0;     ///< probability that a message is held back so that later ones overtake it
  TimeUs delay_min_us = 0;  ///< every copy is delayed uniformly in [min, max]
  TimeUs delay_max_us = 0;
  bool active() const { return loss > 0 || duplicate > 0 || reorder > 0 || delay_max_us > 0; }
  /// Why the options are unusable, or nullptr.
  const char* check() const {
    auto prob = [](double p) { return p >= 0.0 && p <= 1.0; };
    if (!prob(loss) || !prob(duplicate) || !prob(reorder)) return "probabilities must be in [0, 1]";
    if (delay_min_us < 0 || delay_max_us < delay_min_us) return "bad delay range";
    return nullptr;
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
  Chaos(const ChaosOptions& options, std::uint64_t seed) : opt_(options), rng_(seed) {}

  /// A message the core wants sent at `now`.
  void submit(const Message& m, TimeUs now) {
    ++stats_.submitted;
    if (!opt_.active()) return push(m, now);
    if (chance(opt_.loss)) {
      ++stats_.dropped;
      return;
    }
    const int copies = chance(opt_.duplicate) ? 2 : 1;
    if (copies == 2) ++stats_.duplicated;
    for (int c = 0; c < copies; ++c) {
      TimeUs due = now + delay();
      if (chance(opt_.reorder)) {
        // Held back past every copy submitted within the hold: those overtake it.
        ++stats_.reordered;
        due += reorder_hold();
      }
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

 private:
  struct Scheduled {
    TimeUs due;
    std::uint64_t order;
    Message message;
    bool operator>(const Scheduled& o) const { return due != o.due ? due > o.due : order > o.order; }
  };

  void push(const Message& m, TimeUs due) { queue_.push(Scheduled{due, next_order_++, m}); }
  bool chance(double p) { return p > 0.0 && rng_.unit() < p; }
  TimeUs delay() {
    if (opt_.delay_max_us <= 0) return 0;
    const auto span = static_cast<std::uint64_t>(opt_.delay_max_us - opt_.delay_min_us) + 1;
    return opt_.delay_min_us + static_cast<TimeUs>(rng_.below(span));
  }
  TimeUs reorder_hold() const {
    const TimeUs base = opt_.delay_max_us > 1000 ? opt_.delay_max_us : 1000;
    return 2 * base;
  }

  ChaosOptions opt_;
  SplitMix64 rng_;
  ChaosStats stats_;
  std::uint64_t next_order_ = 0;
  std::priority_queue<Scheduled, std::vector<Scheduled>, std::greater<Scheduled>> queue_;
};

}  // namespace roleswap::transport
