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
  # 11") while llvmpipe's worker threads wind down, after the test itself passed — only while
  # other tests load the machine (0 of 8 serial runs, 2 of 2 in a parallel pass): a test that
  # fails is run once more, then the ones still failing up to three times alone, and they fail
  # the suite only if they fail every time.
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)" -L unit --repeat until-pass:2 ||
    ctest --test-dir build-asan --output-on-failure -L unit --rerun-failed --repeat until-pass:3
fi
