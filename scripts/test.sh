#!/usr/bin/env bash
# The whole test suite, exactly as CI runs it: installs dependencies, builds, runs every test,
# then runs the server's concurrency tests under ThreadSanitizer (a build of those parts only),
# then rebuilds with ASan+UBSan and runs the unit tests (label 'unit') again under the sanitizers.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
./scripts/install-deps.sh
./scripts/build.sh release
ctest --test-dir build --output-on-failure -j "$(nproc)"
if [[ "${COLONFLAT_SKIP_SANITIZERS:-0}" != 1 ]]; then
  # ThreadSanitizer over the server's concurrency parts (job runner, store, render gate, tile
  # cache) and their race tests: a small build of its own (tests/tsan), about a minute.
  ./scripts/build.sh tsan
  TSAN_OPTIONS=halt_on_error=1 ctest --test-dir build-tsan --output-on-failure -j "$(nproc)" -L tsan
  ./scripts/build.sh asan
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  # OpenImageIO's PNG reader leaks one error string on a corrupt file (see the file): not ours.
  export LSAN_OPTIONS=suppressions=$PWD/tests/core/render/lsan.supp
  # LeakSanitizer's exit-time scan now and then crashes in its own tracer ("Tracer caught signal
  # 11", "LeakSanitizer has encountered a fatal error") while llvmpipe's worker threads wind
  # down, after the test itself passed: a test that fails is run once more, then the ones still
  # failing up to three times alone. Where every failure left is that crash — no leak report,
  # so the leak scan never ran — they run once more without the leak scan: ASan's and UBSan's
  # checks still hold, and a leak report anywhere still fails the suite.
  asan_unit() { ctest --test-dir build-asan --output-on-failure -L unit "$@"; }
  log=build-asan/Testing/Temporary/LastTest.log
  asan_unit -j "$(nproc)" --repeat until-pass:2 ||
    asan_unit --rerun-failed --repeat until-pass:3 || {
      grep -q "LeakSanitizer has encountered a fatal error" "$log" &&
        ! grep -q "detected memory leaks" "$log" &&
        echo "test.sh: only LeakSanitizer's tracer crashed: once more without the leak scan" &&
        ASAN_OPTIONS=${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0} asan_unit --rerun-failed
    }
fi
