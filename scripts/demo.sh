#!/usr/bin/env bash
# The main job on the built-in phantom study: installs dependencies, builds, generates the
# phantom CT colonography study, loads it back (NIfTI and DICOM) and runs the per-study
# precompute on it (segmentation, centerline, surface, handle removal, conformal map), printing
# summaries, and renders the flattened colon.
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
