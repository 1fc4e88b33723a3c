#!/usr/bin/env bash
# The README's demo command: installs what it needs, builds only the programs it runs, then
#  1. walks the mcpc humanoid full body in MuJoCo (walk_flat, Fig. 3) with mcpc-sim, the controller
#     seeing only encoders, F/T sensors and the IMU: JSON summary, CSV, plots, filmstrip and mp4;
#     then climbs the vertical ladder (Fig. 4C) full body the same way (filmstrip and mp4);
#  2. runs the integrator's WholeBodyController loop (examples/mujoco/whole_body_loop.cpp);
#  3. runs the walking (Fig. 3) and vertical-ladder (Fig. 4C) scenarios on the centroidal plant
#     with Table IV-style timing, and the planner step example.
# Results go to ${MCPC_OUT_DIR:-out}/ (the humanoid's in out/humanoid/).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MCPC_BUILD_DIR:-$root/build}"
out="${MCPC_OUT_DIR:-$root/out}"
"$root/scripts/deps.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DMCPC_WERROR=ON >/dev/null
cmake --build "$build" -j "$(nproc)" --target mcpc-sim whole_body_loop walk_flat ladder \
  planner_step integration_loop
mkdir -p "$out/humanoid"
echo
echo "== walk_flat full body on the humanoid in MuJoCo (mcpc-sim) =="
"$build/tools/mcpc-sim" "$root/examples/motions/walk_flat.yaml" --out "$out/humanoid" --video
echo
echo "== ladder (Fig. 4C) full body on the humanoid in MuJoCo (mcpc-sim) =="
"$build/tools/mcpc-sim" "$root/examples/motions/ladder.yaml" --out "$out/humanoid" --video
echo
"$build/examples/whole_body_loop"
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
echo "mcpc demo done. The humanoid walking in MuJoCo: $out/humanoid/walk_flat_filmstrip.png,"
echo "  $out/humanoid/walk_flat.png (Fig. 3: CoM and ZMP), $out/humanoid/walk_flat.mp4; the ladder:"
echo "  $out/humanoid/ladder_filmstrip.png, $out/humanoid/ladder.mp4"
echo "Centroidal plant: $out/walk_flat.png $out/ladder.png $out/planner_step.png; logs: $out/**/*.csv"
echo "Any motion file: $build/tools/mcpc-sim MOTION.yaml --out DIR  (see README)"
