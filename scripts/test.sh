#!/usr/bin/env bash
# The README's test command: installs what it needs, builds, runs every test (ctest) and the CI
# subset of the mutation list, then runs the unit tests again under AddressSanitizer +
# UndefinedBehaviorSanitizer and replays the fuzz seed corpus (scripts/test_sanitizers.sh;
# MCPC_SKIP_SANITIZERS=1 skips that stage).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# Each stage prints its wall time (CI has 30 minutes on 2 cores: see where they go).
t=$(date +%s)
stage() { echo "test.sh: $1: $(($(date +%s) - t)) s"; t=$(date +%s); }
"$root/scripts/deps.sh"
stage "packages"
"$root/scripts/build.sh"
stage "build"
cd "${MCPC_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j "$(nproc)"
stage "ctest"
# A few mutations (tests/mutations.txt, tagged ci) applied in place to this build: each must make
# its tests fail. The whole list: scripts/mutate.sh (about an hour).
MCPC_MUTATE_DIR="$PWD/mutate" "$root/scripts/mutate.sh" --subset --in-place "$PWD"
stage "mutation subset"
if [ "${MCPC_SKIP_SANITIZERS:-0}" != "1" ]; then
  "$root/scripts/test_sanitizers.sh"
fi
