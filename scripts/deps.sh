#!/usr/bin/env bash
# Installs the Debian 12 packages mcpc needs to build, test (clang-14 and libFuzzer: the sanitizer
# stage and tests/fuzz), benchmark and plot, and the Python module (pybind11) with its tests;
# dart-doc for the Atlas v3 URDF and meshes (examples/robots/atlas_v3.yaml); GNU time for the
# compile-budget tests (tests/compile_budget); nodejs and chromium for the browser replay's viewer
# and its tests (docs/viewer.md), whose npm packages it installs from viewer/package-lock.json
# (npm ci) when viewer/node_modules does not match the lockfile.
# Uses sudo when not root; does nothing when everything is already installed.
set -euo pipefail
packages=(
  build-essential cmake git pkg-config clang-format time
  libeigen3-dev liburdfdom-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libmujoco-dev libqhull-dev libgl-dev
  libosmesa6-dev libpng-dev ffmpeg
  python3-numpy python3-scipy python3-matplotlib
  pybind11-dev python3-dev python3-pytest
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
  dart-doc
  nodejs chromium
)
# Debian's nodejs comes without npm (a nodejs built with npm, like this machine's, has it).
command -v npm >/dev/null 2>&1 || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
viewer="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/viewer"
# viewer/node_modules from the lockfile (npm ci), unless it was installed from this lockfile.
# Without it the viewer is not built and its tests skip, saying so (docs/viewer.md).
npm_ci() {
  if cmp -s "$viewer/package-lock.json" "$viewer/node_modules/.mcpc-package-lock.json"; then
    return 0
  fi
  echo "mcpc: npm ci in $viewer"
  if (cd "$viewer" && npm ci --no-audit --no-fund --loglevel=error); then
    cp "$viewer/package-lock.json" "$viewer/node_modules/.mcpc-package-lock.json"
  else
    echo "mcpc: npm ci failed: the viewer will not be built, its tests skip" >&2
  fi
}
if [ ${#missing[@]} -eq 0 ]; then
  npm_ci
  exit 0
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if ! command -v sudo >/dev/null 2>&1; then
    echo "mcpc: missing packages: ${missing[*]}" >&2
    echo "mcpc: run this as root, or install sudo, to let it apt-get install them" >&2
    exit 1
  fi
  sudo="sudo"
fi
echo "mcpc: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
npm_ci
