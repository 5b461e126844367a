#!/usr/bin/env bash
# Install what is missing, build everything and run every test through ctest;
# the fuzz targets a short run each; then tests once more under sanitizers,
# each pass in its own build folder. SANITIZERS chooses the passes:
#   layers (the default, what CI runs)
#               build-asan  -DPITWALL_SANITIZE=address,undefined: the unit
#               tests of the layers below the agent side (ctest label
#               `layers`, build target pitwall-tests-layers: every test that
#               links only its own libraries: tracks, rules, physics,
#               referee, server core, recorder, integrity, DDS security,
#               scheduling, and tests/unit/{lq,lq_game,mcts,parts,policy,
#               racing_game,view}).
#   1 (all)     build-asan  every test (build target pitwall-tests: the test
#               executables and the programs the tests start) except the
#               trainer's (tests/unit/poca): libtorch is not built with the
#               sanitizers, so a sanitizer build leaves pitwall-train and its
#               tests out (CMakeLists.txt);
#               build-tsan  -DPITWALL_SANITIZE=thread: the tests whose code
#               runs threads of its own: the agent's planner and control
#               threads (test_control_loop), the training environment's
#               stepping threads (train_test_racing_env), and the races over
#               DDS (the server's receive thread, the agents' threads:
#               integration.test_races). The other tests are single-threaded.
#   0           none.
# What `layers` leaves out, and why: the tests that link the whole agent side
# (controllers, integration races, tournament, trainer env) need the agent
# and tools libraries built once more per sanitizer, which from a clean clone
# without a ccache does not fit in CI's 90 minutes beside the main build, its
# tests and the fuzz run (docs/testing.md, Sanitizers, has the measured
# parts). Any sanitizer report fails its test; ctest's time limits grow
# under the sanitizers (tests/CMakeLists.txt). Each part prints its wall time.
#   tools/test.sh [CTEST_ARGS...]   (ctest arguments apply to the first pass)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The trainer (tools/train/) and its tests need libtorch; OpenBLAS makes its
# updates several times faster than the reference BLAS (docs/performance.md).
# Racing needs neither.
EXTRA_PACKAGES="libtorch-dev libopenblas-dev ${EXTRA_PACKAGES:-}"
source "$ROOT/tools/setup.sh"
# Each part's wall time, printed when it ends (docs/testing.md, Sanitizers).
timed() {
  local name="$1" start
  shift
  start=$(date +%s)
  "$@"
  echo "== $name: $(( $(date +%s) - start )) s"
}
run_ctest() {
  local dir="$1"
  shift
  (cd "$dir" && ctest --output-on-failure -j "${CTEST_JOBS:-2}" "$@")
}

timed "main build" build
timed "main ctest" run_ctest "$BUILD_DIR" "$@"

# The fuzz targets under ASan + UBSan, a short fixed run each (FUZZ_RUNS
# inputs, default 20000; FUZZ=0 skips them): tools/fuzz.sh, docs/testing.md.
[ "${FUZZ:-1}" = 0 ] || timed "fuzz build and runs" "$ROOT/tools/fuzz.sh" "${FUZZ_RUNS:-20000}"

SANITIZERS="${SANITIZERS:-layers}"
case "$SANITIZERS" in 0 | layers | 1) ;; *) echo "SANITIZERS: 0, layers or 1, not $SANITIZERS" >&2; exit 2 ;; esac
if [ "$SANITIZERS" = 0 ]; then exit 0; fi

# A sanitizer build: configured once with its option (build() keeps the cache).
sanitized() {
  local dir="$1" sanitize="$2"
  shift 2
  mkdir -p "$dir"
  cmake -S "$ROOT" -B "$dir" -DPITWALL_SANITIZE="$sanitize" > "$dir/configure-sanitize.log" 2>&1 \
    || { cat "$dir/configure-sanitize.log"; exit 1; }
  BUILD_DIR="$dir" build "$@"
}

export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
if [ "$SANITIZERS" = layers ]; then
  timed "ASan + UBSan build (layers)" sanitized "$ROOT/build-asan" address,undefined --target pitwall-tests-layers
  timed "ASan + UBSan ctest (layers)" run_ctest "$ROOT/build-asan" -L layers
  exit 0
fi
timed "ASan + UBSan build" sanitized "$ROOT/build-asan" address,undefined --target pitwall-tests
timed "ASan + UBSan ctest" run_ctest "$ROOT/build-asan"

export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
TSAN_TESTS='^(unit\.test_control_loop\.|unit\.train\.train_test_racing_env\.|integration\.test_races\.)'
timed "TSan build" sanitized "$ROOT/build-tsan" thread --target test_control_loop train_test_racing_env test_races
timed "TSan ctest" run_ctest "$ROOT/build-tsan" -R "$TSAN_TESTS"
