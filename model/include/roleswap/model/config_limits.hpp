// The ranges of the integer fields of a configuration, in one table: spec_from_json checks a
// configuration file's fields (JSON or TOML) against it, and roleswap-check checks its flags against
// the same entries, so a file field and the flag that sets it cannot disagree on their limits.
#pragma once

#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

namespace roleswap::model {

/// One integer field: its key in the configuration (fields of `[timeouts]` under that table), the
/// roleswap-check flag that sets it ("" if none), and its closed range lo..hi.
struct FieldLimit {
  std::string_view field;
  std::string_view flag;
  long lo;
  long hi;
};

inline constexpr long kMaxTimeUs = 1'000'000'000;

inline constexpr std::array kFieldLimits{
    FieldLimit{"robots", "--robots", 2, 15},
    FieldLimit{"attempts", "--attempts", 0, 20},
    FieldLimit{"drop", "--drop", 0, 50},
    FieldLimit{"dup", "--dup", 0, 50},
    FieldLimit{"crash", "--crash", 0, 20},
    FieldLimit{"partitions", "--partitions", 0, 20},
    FieldLimit{"channel_capacity", "--channel-capacity", 1, 40},
    FieldLimit{"quantum_us", "--quantum-us", 1, kMaxTimeUs},
    FieldLimit{"max_delay", "--max-delay", 1, 100},
    FieldLimit{"drift", "--drift", 0, 100},
    // [timeouts]
    FieldLimit{"ack_timeout_us", "", 1, kMaxTimeUs},
    FieldLimit{"lock_timeout_us", "", 1, kMaxTimeUs},
    FieldLimit{"max_resends", "--resends", 0, 20},
    FieldLimit{"backoff_min_us", "", 0, kMaxTimeUs},
    FieldLimit{"backoff_max_us", "", 0, kMaxTimeUs},
    FieldLimit{"lock_retries", "--retries", 0, 20},
    FieldLimit{"max_repairs", "--repairs", 0, 20},
    FieldLimit{"repair_delay_us", "", 1, kMaxTimeUs},
};

/// The entry of `field`; a name not in the table does not compile.
consteval FieldLimit field_limit(std::string_view field) {
  for (const FieldLimit& f : kFieldLimits)
    if (f.field == field) return f;
  throw std::logic_error("no such configuration field");
}

/// The entry a roleswap-check flag sets; a flag not in the table does not compile.
consteval FieldLimit flag_limit(std::string_view flag) {
  for (const FieldLimit& f : kFieldLimits)
    if (!f.flag.empty() && f.flag == flag) return f;
  throw std::logic_error("no configuration field has this flag");
}

/// The number of roles ranges over 1..robots, so its upper limit is the team's size.
constexpr FieldLimit roles_limit(long robots) { return {"roles", "--roles", 1, robots}; }

/// `v` if lo <= v <= hi; otherwise std::invalid_argument "<what> must be between lo and hi".
inline long check_range(long v, long lo, long hi, std::string_view what) {
  if (v < lo || v > hi)
    throw std::invalid_argument(std::string(what) + " must be between " + std::to_string(lo) + " and " + std::to_string(hi));
  return v;
}

/// `v` as a T, checked against `f`; `what` names the field or flag in the error.
template <class T>
T narrow_checked(long v, const FieldLimit& f, std::string_view what) {
  if (f.lo < static_cast<long>(std::numeric_limits<T>::min()) || f.hi > static_cast<long>(std::numeric_limits<T>::max()))
    throw std::logic_error(std::string(f.field) + ": its range does not fit the type it is stored in");
  return static_cast<T>(check_range(v, f.lo, f.hi, what));
}

/// A flag's value checked against its entry; the error names the flag ("--robots must be between 2 and 15").
template <class T>
T flag_value(long v, const FieldLimit& f) {
  return narrow_checked<T>(v, f, f.flag);
}

/// "lo..hi", for help texts.
inline std::string range_text(const FieldLimit& f) { return std::to_string(f.lo) + ".." + std::to_string(f.hi); }

}  // namespace roleswap::model
