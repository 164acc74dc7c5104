#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds warnings-as-errors, runs every CTest test,
# runs the libFuzzer harnesses for a short fixed time, then builds and runs the suite again under
# AddressSanitizer and UndefinedBehaviorSanitizer.
#   scripts/test.sh            everything
#   ROLESWAP_SKIP_SANITIZERS=1 scripts/test.sh     the plain build only
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs="${ROLESWAP_JOBS:-$(nproc)}"

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DROLESWAP_WERROR=ON
cmake --build build -j"$jobs"
ctest --test-dir build -j"$jobs" --output-on-failure --timeout 600

# Coverage-guided fuzzing of every decoder and of a node fed byte streams: a short fixed time each.
if [ "${ROLESWAP_SKIP_LIBFUZZER:-0}" != 1 ]; then
  bash fuzz/run-libfuzzer.sh "${ROLESWAP_LIBFUZZER_SECONDS:-30}"
fi

if [ "${ROLESWAP_SKIP_SANITIZERS:-0}" != 1 ]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DROLESWAP_WERROR=ON \
    -DROLESWAP_SANITIZE=address,undefined -DROLESWAP_BUILD_BENCHMARKS=OFF
  cmake --build build-asan -j"$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan -j"$jobs" --output-on-failure --timeout 900 -LE no_sanitizer
fi
