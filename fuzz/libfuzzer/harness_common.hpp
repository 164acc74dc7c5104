// Shared by the libFuzzer harnesses: a team configuration drawn from the first input bytes, and a
// check that aborts (so that libFuzzer, and the plain corpus runner, report it) with a reason.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "roleswap/roleswap.hpp"

namespace roleswap::fuzzing {

[[noreturn]] inline void fail(const char* what, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: invariant broken: %s\n", file, line, what);
  std::abort();
}
#define ROLESWAP_FUZZ_CHECK(cond) \
  do {                            \
    if (!(cond)) ::roleswap::fuzzing::fail(#cond, __FILE__, __LINE__); \
  } while (0)

/// Reads bytes from the fuzzer's input; past the end it yields zeros.
struct ByteReader {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t pos = 0;
  bool empty() const { return pos >= size; }
  std::uint8_t u8() { return pos < size ? data[pos++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(u16() | (static_cast<std::uint32_t>(u16()) << 16)); }
};

/// A team from 3 bytes: robots 2..16, roles 1..robots, variant, and (bit 7 of the third) role 0
/// pinned to robot 0. Always passes check_config.
inline TeamConfig team_from(ByteReader& in) {
  TeamConfig cfg;
  cfg.robots = static_cast<std::uint8_t>(2 + in.u8() % 15);
  cfg.roles = static_cast<std::uint8_t>(1 + in.u8() % cfg.robots);
  const std::uint8_t b = in.u8();
  cfg.variant = static_cast<Variant>(b % 3);
  if (b & 0x80) cfg.pinned_robot[0] = 0;
  cfg.timing.auto_repair = (b & 0x40) == 0;
  cfg.initial = TeamConfig::identity_assignment(cfg.roles);
  if (check_config(cfg) != nullptr) fail("harness built an invalid team", __FILE__, __LINE__);
  return cfg;
}

}  // namespace roleswap::fuzzing
