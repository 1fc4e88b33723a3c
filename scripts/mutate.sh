#!/usr/bin/env bash
# Mutation check of the test suite: does a test fail when the code is wrong?
#
#   scripts/mutate.sh [--subset] [--only ID[,ID...]] [--list FILE] [--keep] [--check] [--resume]
#                     [--in-place BUILD_DIR]
#
# Reads a list of mutations (default tests/mutations.txt; the format is described at its top),
# copies the source tree to a scratch directory, and for each mutation: applies it to the copy,
# builds only the targets the line names, runs only the ctest tests the line names, and restores
# the file. A mutation is "killed" when one of its tests fails; it "survived" when they all pass.
# Before any mutation the named tests are run once on the unmutated copy: they must pass there,
# or a failure would say nothing about the mutation.
#
#   --subset   only the lines tagged "ci" (a few cheap mutations, for CI)
#   --only     only the given mutation ids
#   --list     another mutation list
#   --keep     keep going after the baseline fails (to see which tests fail unmutated)
#   --check    only check the list (fields, files, every pattern found exactly once)
#   --resume   keep the results of an interrupted run in the scratch directory and run only the
#              mutations it has no result for
#   --in-place mutate the source tree itself and build in BUILD_DIR (configured and built from
#              it already), no scratch copy: what CI does after its own build, so the subset
#              costs a few recompiled objects instead of a second build. Each file is restored
#              from a saved copy (also on INT/TERM), with a fresh time stamp, so the next build
#              of BUILD_DIR recompiles what a mutation touched.
#
# Environment: MCPC_MUTATE_DIR scratch directory (default ${TMPDIR:-/tmp}/mcpc-mutate-<8 hex of
# the source tree's path>, one per tree; reused between runs, so a second run only rebuilds what
# changed; a second run on the same directory while one runs exits 2), MCPC_MUTATE_JOBS build
# and test parallelism (default 2), MCPC_MUTATE_TIMEOUT per-test timeout in seconds (default 900).
# Builds are Release with -DMCPC_WERROR=ON, run under nice -n 10, through ccache when installed.
#
# Exit status: 0 when every mutation was killed, 1 when one survived or could not be applied or
# built (each is a defect of the list or of the tests), 2 on bad usage or a failing baseline.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
list="$root/tests/mutations.txt"
subset=0
keep=0
check=0
resume=0
only=""
in_place=""
while [ $# -gt 0 ]; do
  case "$1" in
    --subset) subset=1 ;;
    --keep) keep=1 ;;
    --check) check=1 ;;
    --resume) resume=1 ;;
    --in-place)
      [ $# -ge 2 ] || { echo "mutate.sh: --in-place needs a build directory" >&2; exit 2; }
      in_place="$(cd "$2" && pwd)" || exit 2
      [ -f "$in_place/CMakeCache.txt" ] || { echo "mutate.sh: $2 is not a configured build" >&2; exit 2; }
      shift
      ;;
    --only)
      [ $# -ge 2 ] || { echo "mutate.sh: --only needs a list of ids" >&2; exit 2; }
      only=",$2,"
      shift
      ;;
    --list)
      [ $# -ge 2 ] || { echo "mutate.sh: --list needs a file" >&2; exit 2; }
      list="$2"
      shift
      ;;
    -h | --help)
      sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'
      exit 0
      ;;
    *)
      echo "mutate.sh: unknown argument '$1' (see --help)" >&2
      exit 2
      ;;
  esac
  shift
done
[ -f "$list" ] || { echo "mutate.sh: no mutation list $list" >&2; exit 2; }

# One scratch directory per source tree (two worktrees' runs must not share the saved file, the
# logs and the results: an in-place run restored another tree's file into its own), and one run
# at a time in it.
scratch="${MCPC_MUTATE_DIR:-${TMPDIR:-/tmp}/mcpc-mutate-$(printf '%s' "$root" | md5sum | cut -c1-8)}"
mkdir -p "$scratch"
exec 9>"$scratch/lock"
if ! flock -n 9; then
  echo "mutate.sh: another run is using $scratch (wait for it, or set MCPC_MUTATE_DIR)" >&2
  exit 2
fi
jobs="${MCPC_MUTATE_JOBS:-2}"
timeout="${MCPC_MUTATE_TIMEOUT:-900}"
tree="$scratch/tree"
build="$tree/build"
if [ -n "$in_place" ]; then
  tree="$root"
  build="$in_place"
fi
logs="$scratch/logs"
saved="$scratch/saved" # in-place: the unmutated file
mkdir -p "$tree" "$logs"

# ---- the list: id | tags | file | find | replace | targets | tests -------------------------
sep=$'\x1f'
ids=() files=() finds=() repls=() targets=() tests=()
line_no=0
bad_list=0
while IFS= read -r line || [ -n "$line" ]; do
  line_no=$((line_no + 1))
  case "$line" in '' | '#'*) continue ;; esac
  IFS="$sep" read -r -a f <<<"${line// | /$sep}"
  if [ "${#f[@]}" -ne 7 ]; then
    echo "mutate.sh: $list:$line_no: ${#f[@]} fields, expected 7 separated by ' | '" >&2
    bad_list=1
    continue
  fi
  id="${f[0]}"
  if [ "$subset" = 1 ] && [[ ",${f[1]}," != *",ci,"* ]]; then continue; fi
  if [ -n "$only" ] && [[ "$only" != *",$id,"* ]]; then continue; fi
  ids+=("$id")
  files+=("${f[2]}")
  finds+=("${f[3]//@NL@/$'\n'}")
  repls+=("${f[4]//@NL@/$'\n'}")
  targets+=("${f[5]}")
  tests+=("${f[6]}")
done <"$list"
[ "$bad_list" = 0 ] || exit 2
n="${#ids[@]}"
[ "$n" -gt 0 ] || { echo "mutate.sh: no mutation selected" >&2; exit 2; }

# Occurrences of a literal string in a file.
count_in() { MUT_FIND="$2" perl -0777 -ne '$n = () = /\Q$ENV{MUT_FIND}\E/g; print $n' "$1"; }

# Every pattern must name exactly one place of the current source: a stale line is an error, not
# a survivor.
for ((i = 0; i < n; i++)); do
  src="$root/${files[$i]}"
  if [ ! -f "$src" ]; then
    echo "mutate.sh: ${ids[$i]}: no file ${files[$i]}" >&2
    bad_list=1
  elif [ "$(count_in "$src" "${finds[$i]}")" != 1 ]; then
    echo "mutate.sh: ${ids[$i]}: the pattern occurs $(count_in "$src" "${finds[$i]}") times" \
      "in ${files[$i]} (must be exactly once)" >&2
    bad_list=1
  fi
done
[ "$bad_list" = 0 ] || exit 2
if [ "$check" = 1 ]; then
  echo "mutate.sh: $n mutations in ${list#"$root"/}: every pattern found once"
  exit 0
fi

# ---- scratch copy of the source tree (the working tree as it is, committed or not) ---------
# Only files whose content differs are copied, with a fresh time stamp, so the scratch build is
# incremental across runs and never older than its sources.
sync_tree() {
  local rel
  (cd "$root" && find . \( -path ./build -o -path './build-*' -o -path ./.git -o -path ./out \) \
    -prune -o -type f -print) | sed 's|^\./||' | sort >"$scratch/files.new"
  while IFS= read -r rel; do
    if ! cmp -s "$root/$rel" "$tree/$rel"; then
      mkdir -p "$(dirname "$tree/$rel")"
      cp "$root/$rel" "$tree/$rel"
    fi
  done <"$scratch/files.new"
  if [ -f "$scratch/files.old" ]; then
    comm -23 "$scratch/files.old" "$scratch/files.new" | while IFS= read -r rel; do
      rm -f "$tree/$rel"
    done
  fi
  mv "$scratch/files.new" "$scratch/files.old"
}
[ -n "$in_place" ] || sync_tree

if [ ! -f "$build/CMakeCache.txt" ]; then
  generator=()
  command -v ninja >/dev/null && generator=(-G Ninja)
  launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  nice -n 10 cmake -S "$tree" -B "$build" "${generator[@]}" "${launcher[@]}" \
    -DCMAKE_BUILD_TYPE=Release -DMCPC_WERROR=ON -DMCPC_BUILD_EXAMPLES=OFF \
    -DMCPC_BUILD_BENCHMARKS=OFF >"$logs/configure.log" 2>&1 ||
    { echo "mutate.sh: configure failed, see $logs/configure.log" >&2; exit 2; }
fi

build_targets() { # targets (space separated) -> log
  # shellcheck disable=SC2086
  nice -n 10 cmake --build "$build" -j "$jobs" --target $1 >>"$2" 2>&1
}
run_tests() { # regex -> log
  nice -n 10 ctest --test-dir "$build" -R "$1" --no-tests=error --timeout "$timeout" \
    -j "$jobs" >>"$2" 2>&1
}

# ---- baseline: every named test passes on the unmutated code --------------------------------
all_targets=$(printf '%s\n' "${targets[@]}" | tr ' ' '\n' | sed '/^$/d' | sort -u | tr '\n' ' ')
echo "mutate.sh: $n mutations from ${list#"$root"/}; scratch $scratch"
echo "mutate.sh: baseline: building $all_targets"
: >"$logs/baseline.log"
if ! build_targets "$all_targets" "$logs/baseline.log"; then
  echo "mutate.sh: the unmutated build fails, see $logs/baseline.log" >&2
  exit 2
fi
# One ctest run per distinct regex (ctest's regular expressions take at most 9 groups, so the
# union of all of them is not one expression).
baseline_ok=1
while IFS= read -r regex; do
  run_tests "$regex" "$logs/baseline.log" || baseline_ok=0
done < <(printf '%s\n' "${tests[@]}" | sort -u)
if [ "$baseline_ok" = 0 ]; then
  echo "mutate.sh: tests fail on the unmutated code (see $logs/baseline.log):" >&2
  grep -E '\((Failed|Timeout|Subprocess aborted|SEGFAULT|Exception)\)' "$logs/baseline.log" >&2 ||
    grep -E 'No tests were found|RegularExpression' "$logs/baseline.log" >&2 || true
  [ "$keep" = 1 ] || exit 2
fi

# ---- one mutation at a time -----------------------------------------------------------------
current=""
restore() {
  if [ -n "$current" ]; then
    if [ -n "$in_place" ]; then
      cp "$saved" "$tree/$current"
    else
      cp "$root/$current" "$tree/$current" # fresh time stamp: the next build sees the change
    fi
    current=""
  fi
}
trap restore EXIT
trap 'restore; exit 130' INT TERM

killed=0 survived=0 broken=0
survivors=() broken_ids=()
results="$scratch/results.txt"
[ "$resume" = 1 ] && [ -f "$results" ] || : >"$results"
# Mutations of a .cpp first: each rebuilds one object, while a header rebuilds every object that
# includes it, so the cheap ones report first.
order=()
for ((i = 0; i < n; i++)); do [[ "${files[$i]}" == *.cpp ]] && order+=("$i"); done
for ((i = 0; i < n; i++)); do [[ "${files[$i]}" != *.cpp ]] && order+=("$i"); done
for i in "${order[@]}"; do
  id="${ids[$i]}"
  if [ "$resume" = 1 ] && previous=$(grep -E "^$id +(killed|SURVIVED) " "$results"); then
    echo "$previous (earlier run)"
    case "$previous" in
      *SURVIVED*)
        survived=$((survived + 1))
        survivors+=("$id")
        ;;
      *) killed=$((killed + 1)) ;;
    esac
    continue
  fi
  file="${files[$i]}"
  log="$logs/$id.log"
  : >"$log"
  start=$(date +%s)
  [ -z "$in_place" ] || cp "$tree/$file" "$saved"
  current="$file"
  MUT_FIND="${finds[$i]}" MUT_REPL="${repls[$i]}" perl -0777 -i -pe \
    'my $f = $ENV{MUT_FIND}; my $r = $ENV{MUT_REPL}; my $k = index($_, $f);
     substr($_, $k, length($f)) = $r if $k >= 0;' "$tree/$file"
  original="$root/$file"
  [ -z "$in_place" ] || original="$saved"
  if cmp -s "$original" "$tree/$file"; then
    result="not-applied"
  elif ! build_targets "${targets[$i]}" "$log"; then
    result="build-error"
  elif run_tests "${tests[$i]}" "$log"; then
    result="SURVIVED"
  else
    result="killed"
  fi
  restore
  failed=$(grep -E '\((Failed|Timeout|Subprocess aborted|SEGFAULT|Exception)\)' "$log" |
    sed -E 's/^[[:space:]]*[0-9]+ - ([^ ]+).*/\1/' | head -n 3 | tr '\n' ' ' || true)
  case "$result" in
    killed) killed=$((killed + 1)) ;;
    SURVIVED)
      survived=$((survived + 1))
      survivors+=("$id")
      ;;
    *)
      broken=$((broken + 1))
      broken_ids+=("$id")
      ;;
  esac
  printf '%-34s %-12s %4ds  %s\n' "$id" "$result" "$(($(date +%s) - start))" "$failed" |
    tee -a "$results"
done

# In place, the build directory still holds the last mutant's binaries: build the unmutated code
# again, so a test run after this one tests the code in the tree.
if [ -n "$in_place" ] && ! build_targets "$all_targets" "$logs/rebuild.log"; then
  echo "mutate.sh: rebuilding the unmutated targets failed, see $logs/rebuild.log" >&2
fi
echo "mutate.sh: $n mutations: $killed killed, $survived survived, $broken not applied or not built"
[ "$survived" = 0 ] || echo "mutate.sh: survived: ${survivors[*]}"
[ "$broken" = 0 ] || echo "mutate.sh: not applied or not built: ${broken_ids[*]} (logs in $logs)"
[ "$survived" = 0 ] && [ "$broken" = 0 ]
