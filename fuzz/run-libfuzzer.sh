#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang (ASan + UBSan) in their own build directory and runs each
# for a fixed time over a copy of its seed corpus. Exits non-zero on a crash, a sanitizer report, a
# broken invariant, a timeout or an out-of-memory (the crashing input is left in the artifact dir).
#
#   fuzz/run-libfuzzer.sh [SECONDS_PER_HARNESS]   (default 30; env BUILD_DIR, JOBS, HARNESSES)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
seconds="${1:-30}"
build="${BUILD_DIR:-$root/build-libfuzzer}"
jobs="${JOBS:-2}"
harnesses="${HARNESSES:-wire node}"
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "usage: $0 [SECONDS_PER_HARNESS]" >&2; exit 2; }

cc="${CC:-clang}"; cxx="${CXX:-clang++}"
command -v "$cxx" >/dev/null || { echo "run-libfuzzer: $cxx not found (clang is required)" >&2; exit 2; }

targets=()
for h in $harnesses; do targets+=("roleswap-libfuzzer-$h"); done
CC="$cc" CXX="$cxx" cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DROLESWAP_BUILD_LIBFUZZER=ON -DROLESWAP_BUILD_TESTS=OFF -DROLESWAP_BUILD_BENCHMARKS=OFF \
  -DROLESWAP_BUILD_EXAMPLES=OFF -DROLESWAP_BUILD_MODEL=OFF -DROLESWAP_BUILD_SIM=OFF \
  -DROLESWAP_BUILD_BEHAVIOURS=OFF -DROLESWAP_BUILD_TRANSPORT=OFF >/dev/null
cmake --build "$build" -j"$jobs" --target "${targets[@]}"

status=0
for h in $harnesses; do
  work="$build/libfuzzer-run/$h"
  rm -rf "$work"
  mkdir -p "$work/corpus" "$work/artifacts"
  cp "$here/corpus/$h/"* "$work/corpus/" 2>/dev/null || true
  echo "== $h: ${seconds}s"
  # -timeout: one input may take at most 5 s (a hang is a failure); -rss_limit_mb: 1 GB.
  if ! UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=abort_on_error=0:detect_leaks=1 \
      "$build/fuzz/roleswap-libfuzzer-$h" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=1024 \
      -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$work/corpus" >"$work/log" 2>&1; then
    echo "!! $h FAILED; log: $work/log, artifacts:"; ls -1 "$work/artifacts"
    tail -40 "$work/log"
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added|cov:" "$work/log" | tail -3 || true
  fi
done
exit $status
