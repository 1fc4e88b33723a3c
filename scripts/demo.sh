#!/usr/bin/env bash
# The README's demo command: installs what it needs, builds, runs the examples and plots them.
# Results (CSV + PNG) go to ${MCPC_OUT_DIR:-out}/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MCPC_BUILD_DIR:-$root/build}"
out="${MCPC_OUT_DIR:-$root/out}"
"$root/scripts/deps.sh"
"$root/scripts/build.sh"
mkdir -p "$out"
"$build/examples/planner_step" "$out/planner_step.csv"
/usr/bin/python3 "$root/scripts/plot_planner_step.py" "$out/planner_step.csv" "$out/planner_step.png"
"$build/examples/integration_loop"
echo
echo "mcpc demo done. Pictures: $out/*.png   Logs: $out/*.csv"
