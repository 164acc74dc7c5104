// Fault points inside the protocol core (FoundationDB's BUGGIFY), for the chaos fuzzer only.
//
// node.hpp marks a few sites with ROLESWAP_FAULT_POINT(site). In normal builds the macro is `false`
// and the sites compile away. When ROLESWAP_FAULT_POINTS is defined (the fuzzer's targets define it,
// nothing else does), node.hpp includes this header and each site asks the decider installed on the
// current thread whether to misbehave there; with no decider installed, it never does.
//
// C++17 (node.hpp is), header-only, no dependency.
#pragma once

#include <cstdint>

namespace roleswap::fuzz {

/// The sites. A site may only do what the fault model already allows (the hardened core must stay
/// safe under it): an early timer is a timing fault, a swallowed acknowledgement a lost message.
enum class FaultSite : std::uint8_t {
  timer_early = 0,    ///< Node::tick: the timer fires although its deadline has not come
  ack_swallowed = 1,  ///< Node::reply: an acknowledgement (not a NACK) is never sent
};
inline constexpr std::uint8_t kFaultSiteCount = 2;
inline constexpr const char* to_string(FaultSite s) {
  switch (s) {
    case FaultSite::timer_early: return "timer_early";
    case FaultSite::ack_swallowed: return "ack_swallowed";
  }
  return "?";
}

/// Decides each evaluation of a site. Installed per thread with FaultPointScope.
class FaultPointDecider {
 public:
  virtual bool hit(FaultSite site) = 0;

 protected:
  ~FaultPointDecider() = default;
};

namespace detail {
inline FaultPointDecider*& current_decider() {
  thread_local FaultPointDecider* d = nullptr;
  return d;
}
}  // namespace detail

inline bool fault_point(FaultSite site) {
  FaultPointDecider* d = detail::current_decider();
  return d != nullptr && d->hit(site);
}

/// Installs a decider on this thread for the scope's lifetime (restoring the one before).
class FaultPointScope {
 public:
  explicit FaultPointScope(FaultPointDecider* d) : previous_(detail::current_decider()) { detail::current_decider() = d; }
  ~FaultPointScope() { detail::current_decider() = previous_; }
  FaultPointScope(const FaultPointScope&) = delete;
  FaultPointScope& operator=(const FaultPointScope&) = delete;

 private:
  FaultPointDecider* previous_;
};

}  // namespace roleswap::fuzz

// Only fault-point builds see the sites live: a normal build that includes this header (to name the
// types) keeps node.hpp's `false`, so every translation unit of a program agrees on Node.
#if defined(ROLESWAP_FAULT_POINTS)
#define ROLESWAP_FAULT_POINT(site) (::roleswap::fuzz::fault_point(::roleswap::fuzz::FaultSite::site))
#endif
