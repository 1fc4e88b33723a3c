#!/usr/bin/env bash
# Browser replays (docs/viewer.md) of every motion in a folder, on one robot, with one command:
#
#   scripts/replays.sh OUT_DIR [--robot ROBOT.yaml] [--motions DIR] [-- MCPC_SIM_ARGS...]
#
# For each MOTION.yaml of DIR (default examples/motions) it runs
#   mcpc-sim MOTION.yaml [--robot ROBOT.yaml] --html OUT_DIR/<robot>/<motion> --no-plots ...
# and prints one line per motion: the run's outcome (performed, not_performed, fell at T s, or
# "no replay" with mcpc-sim's reason: a centroidal-only motion, no initial posture) and the
# replay folder's size. A run that falls still leaves its replay (the fall is in it). Exit 0 once
# every motion has been tried; 1 if mcpc-sim crashed or no replay at all was written.
# MCPC_BUILD_DIR names the build (default build/); the programs must be built
# (cmake --build build --target mcpc-sim; the viewer bundle needs scripts/deps.sh's npm step).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MCPC_BUILD_DIR:-$root/build}"
sim="$build/tools/mcpc-sim"
usage() {
  sed -n '2,4p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
[ $# -ge 1 ] || usage
out="$1"
shift
robot=""
motions="$root/examples/motions"
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --robot) [ $# -ge 2 ] || usage; robot="$2"; shift 2 ;;
    --motions) [ $# -ge 2 ] || usage; motions="$2"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) usage ;;
  esac
done
[ -x "$sim" ] || { echo "replays.sh: $sim not built" >&2; exit 1; }
name="mcpc_humanoid"
if [ -n "$robot" ]; then
  name="$(basename "$robot")"
  name="${name%.*}"
fi
mkdir -p "$out/$name"
written=0
crashed=0
printf '%-22s %-28s %s\n' "motion" "outcome" "replay"
for m in "$motions"/*.yaml; do
  stem="$(basename "$m" .yaml)"
  dir="$out/$name/$stem"
  rm -rf "$dir"
  args=("$m" --html "$dir" --no-plots)
  [ -n "$robot" ] && args+=(--robot "$robot")
  args+=("${extra[@]}")
  json="$("$sim" "${args[@]}" 2>"$out/$name/$stem.err")"
  rc=$?
  outcome="$(printf '%s' "$json" | /usr/bin/python3 -c '
import json, sys
try:
    d = json.load(sys.stdin)
except ValueError:
    sys.exit(1)
if d.get("fell"):
    print("fell at %.2f s" % d.get("fall_time", float("nan")))
else:
    print(d.get("outcome", "?"))
' 2>/dev/null)"
  if [ -z "$outcome" ]; then
    reason="$(grep -m 1 . "$out/$name/$stem.err")"
    reason="${reason#mcpc-sim: }"
    reason="${reason#"$m": }"
    outcome="no replay (exit $rc): $reason"
    [ "$rc" -gt 2 ] && crashed=1
  fi
  size="-"
  if [ -f "$dir/index.html" ]; then
    size="$(du -sh "$dir" | cut -f1)"
    written=$((written + 1))
  fi
  printf '%-22s %-28s %s\n' "$stem" "${outcome:0:70}" "$size"
done
echo "replays.sh: $written replays in $out/$name (open index.html of each from disk)"
[ "$crashed" -eq 0 ] && [ "$written" -gt 0 ]
