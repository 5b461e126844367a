#!/usr/bin/env bash
# Races 64 karts (configs/race-64-{lockstep,realtime}.race: 64 lane followers,
# one lap of the 1.1 km oval, 65 DDS participants) and prints what
# docs/performance.md records: wall time, ticks, simulated time, karts home,
# late controls, control latency p50/p99/max and the memory of the server and
# its 64 agents together (sum of VmRSS, sampled every 0.5 s; the peak).
# Exits non-zero when a race did not complete or a kart did not finish.
# Run it inside a network namespace of its own when others race on this host:
#   ip netns exec pw-NAME tools/race-64.sh [BIN_DIR] [lockstep|realtime ...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/build/bin}"
shift || true
MODES=("$@")
[ ${#MODES[@]} -gt 0 ] || MODES=(lockstep realtime)
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
status=0

# Sum of VmRSS (kB) of `pid` and all its descendants.
tree_rss() {
  local pids=("$1") all=() p r kb=0
  while [ ${#pids[@]} -gt 0 ]; do
    all+=("${pids[@]}")
    mapfile -t pids < <(for p in "${pids[@]}"; do cat "/proc/$p/task/"*/children 2>/dev/null; done | tr ' ' '\n' | grep . || true)
  done
  for p in "${all[@]}"; do
    r=$(awk '/^VmRSS/ {print $2}' "/proc/$p/status" 2>/dev/null || true)  # empty: gone, or a zombie
    kb=$((kb + ${r:-0}))
  done
  echo "$kb"
}

field() { grep -o "\"$1\": *\"\?[0-9.e+-]*" "$2" | head -n 1 | sed 's/.*: *"\?//'; }
ms() { awk -v us="${1:-0}" 'BEGIN { print us / 1000 }'; }
sum_field() { grep -o "\"$1\": *[0-9]*" "$2" | awk -F: '{s += $2} END {print s + 0}'; }

printf '| mode | wall s | ticks | race s | karts home | late controls | latency p50 / p99 / max ms | peak memory MB (65 processes) |\n'
printf '|---|---|---|---|---|---|---|---|\n'
for mode in "${MODES[@]}"; do
  config="$ROOT/configs/race-64-$mode.race"
  "$BIN/pitwall-race" --config "$config" --out "$OUT/$mode" --log-level warn > "$OUT/$mode.log" 2>&1 &
  race=$!
  peak=0
  while kill -0 "$race" 2>/dev/null; do
    kb=$(tree_rss "$race")
    [ "$kb" -gt "$peak" ] && peak=$kb
    sleep 0.5
  done
  rc=0
  wait "$race" || rc=$?
  results="$OUT/$mode/results.json"
  if [ "$rc" -ne 0 ] || [ ! -f "$results" ]; then
    echo "$mode: race failed (exit $rc), log:" >&2
    grep -v '^  DNF' "$OUT/$mode.log" | tail -n 20 >&2
    status=1
    continue
  fi
  home=$(grep -o '"finished": *true' "$results" | wc -l)
  late=$(sum_field late_controls "$results")
  p50=$(field p50_us "$results") p99=$(field p99_us "$results") max=$(field max_us "$results")
  printf '| %s | %.1f | %s | %.1f | %s / 64 | %s | %.2f / %.2f / %.2f | %d |\n' "$mode" "$(field wall_time "$results")" \
    "$(field ticks "$results")" "$(field race_time "$results")" "$home" "$late" \
    "$(ms "$p50")" "$(ms "$p99")" "$(ms "$max")" \
    $((peak / 1024))
  grep -q '"completed": *true' "$results" || { echo "$mode: not completed" >&2; status=1; }
  [ "$home" -eq 64 ] || { echo "$mode: $home of 64 karts home" >&2; status=1; }
done
exit "$status"
