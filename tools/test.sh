#!/usr/bin/env bash
# Install what is missing, build everything and run every test through ctest;
# then the tests once more under sanitizers, each in its own build folder:
#   build-asan  -DPITWALL_SANITIZE=address,undefined: every test (the build
#               target pitwall-tests: the test executables and the programs
#               the tests start; tools no test runs are not built) except
#               the trainer's (tests/unit/poca): libtorch is not built with
#               the sanitizers, so a sanitizer build leaves pitwall-train and
#               its tests out (CMakeLists.txt). The trainer's environment,
#               rewards and returns (tests/unit/train) do run.
#   build-tsan  -DPITWALL_SANITIZE=thread: the tests whose code runs threads
#               of its own: the agent's planner and control threads
#               (test_control_loop), the training environment's stepping
#               threads (train_test_racing_env), and the races over DDS (the
#               server's receive thread, the agents' threads:
#               integration.test_races). The other tests are single-threaded.
# Any sanitizer report fails its test; ctest's time limits grow under the
# sanitizers (tests/CMakeLists.txt). The two passes are off by default
# (SANITIZERS=1 runs them): from a clean clone without a ccache they do not
# fit in CI's 90 minutes beside the main build, its tests and the fuzz run
# (the measured parts: docs/testing.md, Sanitizers). Each part prints its
# wall time as it ends.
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

if [ "${SANITIZERS:-0}" != 1 ]; then exit 0; fi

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
timed "ASan + UBSan build" sanitized "$ROOT/build-asan" address,undefined --target pitwall-tests
timed "ASan + UBSan ctest" run_ctest "$ROOT/build-asan"

export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
TSAN_TESTS='^(unit\.test_control_loop\.|unit\.train\.train_test_racing_env\.|integration\.test_races\.)'
timed "TSan build" sanitized "$ROOT/build-tsan" thread --target test_control_loop train_test_racing_env test_races
timed "TSan ctest" run_ctest "$ROOT/build-tsan" -R "$TSAN_TESTS"
