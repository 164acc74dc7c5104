// A stable 64-bit hash of byte strings: the same value on every platform and build, so that state
// fingerprints and trace files can be compared across machines.
#pragma once

#include <cstddef>
#include <cstdint>

namespace roleswap {

/// Mixes 8-byte little-endian words with the SplitMix64 finaliser, then folds in the length.
inline constexpr std::uint64_t stable_hash(const std::uint8_t* data, std::size_t size,
                                           std::uint64_t seed = 0x2545F4914F6CDD1Dull) {
  auto mix = [](std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  std::uint64_t h = seed;
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    std::uint64_t w = 0;
    for (std::size_t b = 0; b < 8; ++b) w |= std::uint64_t{data[i + b]} << (8 * b);
    h = mix(h ^ w) + 0x9E3779B97F4A7C15ull;
  }
  std::uint64_t tail = 0;
  for (std::size_t b = 0; i + b < size; ++b) tail |= std::uint64_t{data[i + b]} << (8 * b);
  return mix(h ^ tail ^ (std::uint64_t{size} << 56));
}

}  // namespace roleswap
