#!/usr/bin/env bash
# Builds and runs one libFuzzer target for a while:
#
#   scripts/fuzz.sh TARGET SECONDS [libFuzzer options...]
#
# TARGET: motion_file | urdf | nnls | dare | controller (tests/fuzz/fuzz_TARGET.cpp). The build
# (${MCPC_FUZZ_BUILD_DIR:-build-fuzz}) uses clang-14 with the whole project instrumented,
# -fsanitize=fuzzer,address,undefined (UBSan aborts: -fno-sanitize-recover). The run starts from
# the committed seed corpus tests/fuzz/corpus/TARGET, writes new inputs to
# build-fuzz/corpus/TARGET and crash, leak and timeout reproducers to build-fuzz/crashes/TARGET/.
# To grow the committed seeds: fuzz_TARGET -merge=1 tests/fuzz/corpus/TARGET build-fuzz/corpus/TARGET
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ $# -lt 2 ]; then
  echo "usage: $0 TARGET SECONDS [libFuzzer options...]" >&2
  exit 2
fi
target="$1"
seconds="$2"
shift 2
if [ ! -f "$root/tests/fuzz/fuzz_$target.cpp" ]; then
  echo "fuzz.sh: no target '$target' (tests/fuzz/fuzz_$target.cpp)" >&2
  exit 2
fi
cxx="${MCPC_FUZZ_CXX:-clang++-14}"
if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "fuzz.sh: $cxx not found (scripts/deps.sh installs clang-14 and libfuzzer-14-dev)" >&2
  exit 1
fi
build="${MCPC_FUZZ_BUILD_DIR:-$root/build-fuzz}"
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
flags="$flags -fno-omit-frame-pointer"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g -DNDEBUG" \
  -DMCPC_BUILD_FUZZERS=ON -DMCPC_BUILD_TESTS=OFF \
  -DMCPC_BUILD_BENCHMARKS=OFF -DMCPC_BUILD_EXAMPLES=OFF -DMCPC_BUILD_TOOLS=OFF -DMCPC_WERROR=OFF \
  >/dev/null
cmake --build "$build" -j "$(nproc)" --target "fuzz_$target"
mkdir -p "$build/corpus/$target" "$build/crashes/$target"
exec "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -print_final_stats=1 \
  -artifact_prefix="$build/crashes/$target/" "$@" \
  "$build/corpus/$target" "$root/tests/fuzz/corpus/$target"
