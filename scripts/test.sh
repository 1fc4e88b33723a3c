#!/usr/bin/env bash
# The README's test command: installs what it needs, builds, runs every test (ctest). With
# MCPC_SANITIZERS=1 it then runs the unit tests again under AddressSanitizer +
# UndefinedBehaviorSanitizer (scripts/test_sanitizers.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/deps.sh"
"$root/scripts/build.sh"
cd "${MCPC_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j "$(nproc)"
if [ "${MCPC_SANITIZERS:-0}" = "1" ]; then
  "$root/scripts/test_sanitizers.sh"
fi
