#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan + coverage) in build-fuzz/ and runs each
# for N seconds from a seed corpus written by the library's own writers.
#   tests/fuzz/run.sh [SECONDS_PER_TARGET=60] [TARGET...]
# targets: nifti metaimage vtk ply flat_mesh (all of them by default); JOBS=N build jobs (2).
# Crashes land in build-fuzz/fuzz/artifacts/<target>/; reproduce with
#   build-fuzz/tests/fuzz/fuzz_<target> <artifact file>
set -euo pipefail
seconds=${1:-60}
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(nifti metaimage vtk ply flat_mesh)

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$root/build-fuzz
jobs=${JOBS:-2}

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DCOLONFLAT_SANITIZE=ON -DCOLONFLAT_BENCH=OFF \
  -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link >/dev/null
cmake --build "$build" -j"$jobs" --target fuzz_seeds "${targets[@]/#/fuzz_}"

status=0
for t in "${targets[@]}"; do
  corpus=$build/fuzz/corpus/$t
  artifacts=$build/fuzz/artifacts/$t
  mkdir -p "$corpus" "$artifacts"
  "$build/tests/fuzz/fuzz_seeds" "$t" "$corpus"
  echo "== fuzz_$t for ${seconds}s (corpus $corpus)"
  # -rss_limit_mb: the volume targets read with small VolumeLimits and the mesh readers check
  # counts against the file size, so 2 GiB means a reader bug.
  if ! "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=2048 \
      -timeout=10 -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts/" \
      "$corpus"; then
    echo "!! fuzz_$t found a problem: see $artifacts/" >&2
    status=1
  fi
done
exit $status
