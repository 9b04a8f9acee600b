#!/usr/bin/env bash
# Installs every system dependency of colonflat from Debian 12 packages.
# The one list of dependencies: README, CI and docker/Dockerfile all call this script.
# Idempotent: when every package is present it only checks (no apt-get update).
set -euo pipefail

# Build toolchain and libraries (the design's packages plus DICOM, CLI, tests, benchmarks).
BUILD_PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev libopenmesh-dev
  libcpp-httplib-dev libssl-dev libbrotli-dev zlib1g-dev
  nlohmann-json3-dev libopenimageio-dev
  libegl-dev libgl-dev libegl1-mesa-dev libgl1-mesa-dri libglx-mesa0
  libdcmtk-dev dcmtk
  libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  libsqlite3-dev sqlite3 libsuitesparse-dev
  libzip-dev zip openssl  # zip, openssl: the tests make archives and certificates
  chromium  # the viewer tests drive it headless (tests/web)
  libopenblas0-pthread  # CHOLMOD's supernodal kernels: 2.4x faster than reference BLAS
  orthanc orthanc-dicomweb dicom3tools  # the PACS tests: a real DICOMweb server, dciodvfy
)
# Runtime-only list, used by the runtime stage of docker/Dockerfile (--runtime).
RUNTIME_PACKAGES=(
  ca-certificates libgl1-mesa-dri libegl1 libgl1 libglx-mesa0
  libopenmesh1 libopenimageio2.4 libdcmtk17 libcpp-httplib0.11
  libsqlite3-0 libcholmod3 libopenblas0-pthread libzip4 zlib1g libssl3 libgomp1
  curl  # the Docker HEALTHCHECK on /healthz
)
WEB_TOOLS=(nodejs npm)
# Peers that benchmarks compare against (bench/*.py, bench/*.sh): installed with --bench only.
BENCH_PACKAGES=(python3-vtk9 python3-numpy time xvfb wrk nginx-light)  # xvfb: VTK renders through GLX only

mode=build
case "${1:-}" in
  --runtime) mode=runtime ;;
  --bench) mode=bench ;;
  "") ;;
  *) echo "usage: scripts/install-deps.sh [--runtime|--bench]" >&2; exit 2 ;;
esac

missing() {
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}

install_packages() {
  local need
  mapfile -t need < <(missing "$@")
  ((${#need[@]} == 0)) && return 0
  echo "install-deps: installing ${need[*]}" >&2
  local sudo=""
  [[ $(id -u) -ne 0 ]] && sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
}

if [[ $mode == runtime ]]; then
  install_packages "${RUNTIME_PACKAGES[@]}"
  exit 0
fi

install_packages "${BUILD_PACKAGES[@]}"
[[ $mode == bench ]] && install_packages "${BENCH_PACKAGES[@]}"
# Node.js may come from elsewhere (e.g. a preinstalled nodesource build); only install Debian's if absent.
if ! command -v npm >/dev/null 2>&1; then install_packages "${WEB_TOOLS[@]}"; fi

# Web viewer dependencies from the committed lockfile, only when it changed.
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [[ -f "$here/web/package-lock.json" ]]; then
  stamp="$here/web/node_modules/.lock-stamp"
  if [[ ! -f "$stamp" ]] || ! cmp -s "$here/web/package-lock.json" "$stamp"; then
    (cd "$here/web" && npm ci --no-audit --no-fund --loglevel=error)
    cp "$here/web/package-lock.json" "$stamp"
  fi
fi
