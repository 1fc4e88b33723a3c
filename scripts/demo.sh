#!/usr/bin/env bash
# The README's demo command: installs what it needs, builds, runs the walking (Fig. 3) and
# vertical-ladder (Fig. 4C) scenarios on the centroidal closed-loop plant plus the planner and
# integration examples, and plots them. Results (CSV + PNG) go to ${MCPC_OUT_DIR:-out}/.
# Any other scenario: build/examples/<name> out && /usr/bin/python3 scripts/plot_scenario.py ...
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MCPC_BUILD_DIR:-$root/build}"
out="${MCPC_OUT_DIR:-$root/out}"
"$root/scripts/deps.sh"
"$root/scripts/build.sh"
mkdir -p "$out"
for scenario in walk_flat ladder; do
  echo
  "$build/examples/$scenario" "$out"
  /usr/bin/python3 "$root/scripts/plot_scenario.py" "$out/$scenario.csv" "$out/$scenario.png"
done
echo
"$build/examples/planner_step" "$out/planner_step.csv"
/usr/bin/python3 "$root/scripts/plot_planner_step.py" "$out/planner_step.csv" "$out/planner_step.png"
echo
"$build/examples/integration_loop"
echo
echo "mcpc demo done. Pictures: $out/walk_flat.png $out/ladder.png $out/planner_step.png"
echo "Logs: $out/*.csv"
