#!/usr/bin/env bash
# The main job on the built-in phantom study: installs dependencies, builds, generates the
# phantom CT colonography study, loads it back (NIfTI and DICOM) and runs the per-study
# precompute on it (segmentation, centerline, surface, handle removal, conformal map), printing
# summaries, and renders the flattened colon. Then serves it: the same study computed through the
# API by `colonflat serve`, with the prone scan of the same patient beside it (one exam of two
# series, registered), the viewer at the printed URLs, until Ctrl-C.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
./scripts/install-deps.sh
./scripts/build.sh release
study=${COLONFLAT_DEMO_DIR:-build/demo/phantom}
./build/colonflat phantom --out "$study" --size "${COLONFLAT_DEMO_SIZE:-small}"
./build/colonflat info "$study/ct.nii.gz"
./build/colonflat info "$study/dicom"
./build/colonflat flatten "$study/dicom" --out "$study-study"
./build/colonflat render "$study-study" --out "$study-study/flat.png" --width 256
echo "demo phantom: $study (truth in $study/truth.json); precomputed study: $study-study;"
echo "flattened colon: $study-study/flat.png"
[[ "${COLONFLAT_DEMO_SERVE:-1}" == 1 ]] || exit 0
# The prone scan of the same phantom patient: with the supine DICOM series, one exam.
./build/colonflat phantom --out "$study-prone" --size "${COLONFLAT_DEMO_SIZE:-small}" --position prone
port=${COLONFLAT_DEMO_PORT:-8080}
./build/colonflat serve --data "$(dirname "$study")/data" --port "$port" \
  --import-root "$(dirname "$study")" --no-access-log &
server=$!
trap 'kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true' EXIT
node scripts/demo_study.mjs "http://127.0.0.1:$port" "supine:$(basename "$study")/dicom" \
  "prone:$(basename "$study")-prone/dicom"
wait "$server"
