#!/usr/bin/env bash
# The README's test command: installs what it needs, builds, runs every test (ctest).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/deps.sh"
"$root/scripts/build.sh"
cd "${MCPC_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j "$(nproc)"
