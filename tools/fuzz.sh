#!/usr/bin/env bash
# The libFuzzer targets of tests/fuzz/ (one per decoder of outside input:
# race configs, tracks, tournament specs, replays, records, the server's and
# the agents' wire messages), built with clang in a folder of their own with
# -DPITWALL_FUZZ=ON (-fsanitize=fuzzer,address,undefined), then each run for
# a fixed number of inputs from its committed seed corpus
# (tests/fuzz/corpus/<target>/), or for at most FUZZ_MAX_SECONDS (default 40)
# when that comes first (the slow targets: track, replay_view). The random
# seed is fixed, so a run of a fixed number of inputs is repeatable.
# A finding (crash, sanitizer report, leak, timeout, out of memory) stops the
# script with exit 1; the input is saved as FUZZ_BUILD_DIR/findings/<target>-*
# (make it a regression input: tests/fuzz/regressions/<target>/, docs/testing.md).
#   tools/fuzz.sh [RUNS [TARGET...]]   RUNS inputs per target (default 20000)
#   FUZZ_BUILD_DIR (default build-fuzz), JOBS (compile jobs, default nproc),
#   FUZZ_ARGS (more libFuzzer flags, e.g. -max_len=65536)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUNS="${1:-20000}"
shift || true
DIR="${FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
mkdir -p "$DIR/findings"

echo "== fuzz targets: building in $DIR"
start=$(date +%s)
# -O1 and line tables only: quicker to compile than -O2 -g (Eigen code),
# fast enough to fuzz, and asserts stay on.
CC=clang CXX=clang++ cmake -S "$ROOT" -B "$DIR" -DPITWALL_FUZZ=ON -DBUILD_TESTING=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" > "$DIR/configure.log" 2>&1 \
  || { cat "$DIR/configure.log"; exit 1; }
cmake --build "$DIR" -j "${JOBS:-$(nproc)}" --target fuzz
echo "== fuzz targets built in $(( $(date +%s) - start )) s"

export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for exe in "$DIR"/bin/fuzz_*; do targets+=("$(basename "$exe" | sed 's/^fuzz_//')"); done
fi
for t in "${targets[@]}"; do
  # New inputs go to a scratch folder, never into the committed corpus.
  scratch="$(mktemp -d)"
  t0=$(date +%s)
  if ! "$DIR/bin/fuzz_$t" -runs="$RUNS" -max_total_time="${FUZZ_MAX_SECONDS:-40}" -seed=1 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$DIR/findings/$t-" ${FUZZ_ARGS:-} "$scratch" "$ROOT/tests/fuzz/corpus/$t" \
      > "$DIR/fuzz_$t.log" 2>&1; then
    tail -n 60 "$DIR/fuzz_$t.log"
    rm -rf "$scratch"
    echo "== fuzz_$t: FINDING (log: $DIR/fuzz_$t.log; input: $DIR/findings/$t-*)"
    exit 1
  fi
  rm -rf "$scratch"
  done_line=$(grep -E '^#[0-9]+.*(DONE|cov:)' "$DIR/fuzz_$t.log" | tail -n 1 || true)
  echo "== fuzz_$t: no finding in $(( $(date +%s) - t0 )) s: $done_line"
done
