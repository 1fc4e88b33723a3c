#!/usr/bin/env bash
# Configures and builds mcpc into ${MCPC_BUILD_DIR:-build} with warnings as errors.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MCPC_BUILD_DIR:-$root/build}"
# MCPC_REQUIRE_ALL: every test module's dependency must be found (deps.sh installs them).
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DMCPC_WERROR=ON -DMCPC_REQUIRE_ALL=ON "$@"
cmake --build "$build" -j "$(nproc)"
