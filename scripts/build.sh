#!/usr/bin/env bash
# Configures and builds mcpc into ${MCPC_BUILD_DIR:-build} with warnings as errors.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MCPC_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DMCPC_WERROR=ON "$@"
cmake --build "$build" -j "$(nproc)"
