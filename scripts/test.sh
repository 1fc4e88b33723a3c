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
ctest --output-on-failure -j "$(nproc)" | tee ctest.log
# A skipped test (GTEST_SKIP: no AVX2, a missing package) is not a pass: count them, and fail
# unless MCPC_ALLOW_SKIPS=1 (a machine that cannot run them, said so by its user).
skipped=$(grep -c -E '\*\*\*Skipped|Not Run \(Skipped\)' ctest.log || true)
echo "test.sh: $skipped tests skipped"
if [ "$skipped" != "0" ]; then
  grep -E '\*\*\*Skipped|Not Run \(Skipped\)' ctest.log || true
  if [ "${MCPC_ALLOW_SKIPS:-0}" != "1" ]; then
    echo "test.sh: skipped tests fail the run (MCPC_ALLOW_SKIPS=1 accepts them)" >&2
    exit 1
  fi
fi
stage "ctest"
# A few mutations (tests/mutations.txt, tagged ci) applied in place to this build: each must make
# its tests fail. The whole list: scripts/mutate.sh (about an hour).
MCPC_MUTATE_DIR="$PWD/mutate" "$root/scripts/mutate.sh" --subset --in-place "$PWD"
stage "mutation subset"
if [ "${MCPC_SKIP_SANITIZERS:-0}" != "1" ]; then
  "$root/scripts/test_sanitizers.sh"
fi
