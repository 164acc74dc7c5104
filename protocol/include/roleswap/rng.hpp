// Pseudo-random generators whose sequences are fixed by this project (not by a standard library), so
// that a seed replays the same run on every platform and release.
#pragma once

#include <cstdint>

namespace roleswap {

/// SplitMix64 (Steele, Lea, Flood 2014): seeds everything else; also a fine 64-bit generator.
struct SplitMix64 {
  std::uint64_t state;
  constexpr explicit SplitMix64(std::uint64_t seed) : state(seed) {}
  constexpr std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, bound) for bound > 0 (Lemire's multiply-shift; the tiny bias is irrelevant here).
  constexpr std::uint64_t below(std::uint64_t bound) {
    __extension__ typedef unsigned __int128 u128;
    return static_cast<std::uint64_t>((static_cast<u128>(next()) * bound) >> 64);
  }
  /// Uniform in [0, 1).
  constexpr double unit() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

/// Marsaglia's xorshift32: four bytes of state, enough for a node's back-off jitter.
struct Xorshift32 {
  static constexpr std::uint32_t seed_state(std::uint64_t seed) {
    SplitMix64 s(seed);
    const auto v = static_cast<std::uint32_t>(s.next() >> 32);
    return v == 0 ? 0x9E3779B9u : v;
  }
  static constexpr std::uint32_t next(std::uint32_t& state) {
    std::uint32_t x = state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    state = x;
    return x;
  }
};

}  // namespace roleswap
