#include "roleswap/fuzz/engine.hpp"

namespace roleswap::fuzz {

const char* to_string(Violation v) {
  switch (v) {
    case Violation::none: return "none";
    case Violation::S1:
    case Violation::S2:
    case Violation::S3: return model::to_string(*to_property(v));  // the explorer's names
    case Violation::liveness: return "liveness";
  }
  return "?";
}

TimeUs liveness_bound(const TeamConfig& team, const FaultConfig& faults) {
  const Timing& t = team.timing;
  const TimeUs hop = faults.max_delay_us + faults.jitter_us + faults.dup_max_lag_us;
  const TimeUs one_attempt = t.backoff_max_us + t.lock_timeout_us +
                             static_cast<TimeUs>(t.max_resends + 2) * (t.ack_timeout_us + 2 * hop);
  const TimeUs bound = 2 * (2 * t.repair_delay_us + static_cast<TimeUs>(t.lock_retries + 1) * one_attempt);
  // Clocks that run slow stretch every timeout.
  return static_cast<TimeUs>(static_cast<double>(bound) * (1.0 + faults.max_drift_ppm * 1e-6)) + faults.max_clock_offset_us;
}

}  // namespace roleswap::fuzz
