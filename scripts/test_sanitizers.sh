#!/usr/bin/env bash
# The unit tests under AddressSanitizer + UndefinedBehaviorSanitizer, in a second build tree
# (${MCPC_ASAN_BUILD_DIR:-build-asan}, clang-14, RelWithDebInfo, benchmarks and examples off; any
# sanitizer report fails the test; compiler warnings are the gcc stage's job). The same tree
# builds the libFuzzer targets of tests/fuzz and replays their committed seed corpus once (ctest
# fuzz_replay_*). The allocation-counting tests keep working: under ASan the counter uses the
# sanitizer's malloc hooks (tests/common/alloc_counter.cpp).
#
# Excluded, with the reason:
#   consumer_*             install the library and build a separate project against it with that
#                          project's own flags: an instrumented archive would need the consumer
#                          built with -fsanitize too; the main stage (scripts/test.sh) covers them.
#   clang_format_clean     a source check, nothing runs under the sanitizers.
#   ClosedLoop.PushRecoverySweep  a sweep of 60 closed-loop simulations: 2.5 s natively, ~200 s
#                          under ASan + UBSan; the closed-loop code it runs is exercised by the
#                          other ClosedLoop tests, which stay in.
#   tests/math/test_dare.cpp  (not built: MCPC_SKIP_TEST_FILES) the Riccati solver's accuracy
#                          against scipy and 60-digit solutions at three sizes: 109 s of clang with
#                          the sanitizers, a sixth of this stage's compile, for fixed-size code
#                          without heap or pointer arithmetic of its own. The solver still runs
#                          instrumented: fuzz_dare replays its corpus through it and test_preview
#                          builds planners (the 3 x 1 size); the gcc stage runs test_dare.
#   tests/header_only      (not built: MCPC_SKIP_TEST_MODULES) compiles the whole core twice in
#                          header-only mode to check that mode links and agrees with the compiled
#                          one; the code it runs is the same the other tests run instrumented, and
#                          the gcc stage checks the mode. It was the longest compile of this stage.
#   tests/compile_budget   (not added: MCPC_SKIP_TEST_MODULES) times a header-only compile with
#                          gcc's budget; nothing in it runs instrumented. The gcc stage runs it.
# The MuJoCo backend and the full-body humanoid runs (tests/mujoco, tests/humanoid) are left out
# by default (-DMCPC_WITH_MUJOCO=OFF) to keep CI within its 30 minutes: they add about 4 minutes
# of build and 2 of tests under the sanitizers. MCPC_ASAN_MUJOCO=1 includes them (measured clean:
# 329 of 329 tests, Mesa's own leaks suppressed by tests/sanitizers/lsan.supp).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${MCPC_ASAN_BUILD_DIR:-$root/build-asan}"
cxx="${MCPC_ASAN_CXX:-clang++-14}"
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
start=$(date +%s)
# -O1 (the sanitizers' recommendation): -O2 takes 7 times longer on the fixed-size Kronecker code
# of the Riccati tests (167 s against 24 s for test_dare.cpp) for little run-time gain here.
# No Python module: a sanitized extension cannot be loaded into Debian's unsanitized python3
# (undefined __ubsan_* symbols); the gcc stage runs the Python tests.
# -gline-tables-only: the sanitizers' reports need file and line, not full debug info (which
# costs compile and link time on the Eigen-heavy tests).
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
  -DMCPC_BUILD_BENCHMARKS=OFF -DMCPC_BUILD_EXAMPLES=OFF \
  -DMCPC_BUILD_FUZZERS=ON -DMCPC_WERROR=ON -DMCPC_WITH_PYTHON=OFF "-DMCPC_SKIP_TEST_MODULES=header_only;compile_budget" \
  -DMCPC_SKIP_TEST_FILES=test_dare \
  -DMCPC_WITH_MUJOCO="$([ "${MCPC_ASAN_MUJOCO:-0}" = "1" ] && echo ON || echo OFF)" "$@" >/dev/null
cmake --build "$build" -j "$(nproc)"
cd "$build"
export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
# Leaks inside Mesa's software OpenGL (the renderer tests) are the library's, not mcpc's.
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
# Timing guards (e.g. the humanoid's update p50 < 100 us) do not hold under the sanitizers'
# 5-20x slowdown; the tests skip them when this is set.
export MCPC_SANITIZED=1
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --output-on-failure -j "$(nproc)" \
  -E '^(consumer_.*|clang_format_clean|ClosedLoop\.PushRecoverySweep)$'
echo "sanitizer stage: $(($(date +%s) - start)) s"
