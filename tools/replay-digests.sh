#!/usr/bin/env bash
# Races each lockstep config and prints the SHA-256 of its replay: two builds
# that print the same digests raced identically (lockstep replays are
# byte-identical for one config and build behaviour). Used to show that a
# refactor changed no behaviour. A race in which the server gave up waiting
# for a hung agent's control (late_controls > 0) or lost an agent
# (agent_lost > 0) depended on timing: its digest is marked and the script
# exits non-zero.
#   tools/replay-digests.sh [BIN_DIR] [CONFIG...]
# Default configs: the main race and the paper's controllers' example races.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/build/bin}"
shift || true
CONFIGS=("$@")
[ ${#CONFIGS[@]} -gt 0 ] || CONFIGS=("$ROOT"/configs/race-2v2-{complex,lqng,mcts,rl}.race)
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
for c in "${CONFIGS[@]}"; do
  name="$(basename "$c" .race)"
  "$BIN/pitwall-race" --config "$c" --out "$OUT/$name" --log-level warn > "$OUT/$name.log" 2>&1 \
    || { echo "$name: race failed (log below)" >&2; tail -n 20 "$OUT/$name.log" >&2; status=1; continue; }
  late=$(grep -oE '"(late_controls|agent_lost)": *[0-9]*' "$OUT/$name/results.json" | awk -F: '{s += $2} END {print s + 0}')
  digest="$(sha256sum < "$OUT/$name/race.replay" | cut -d' ' -f1)"
  if [ "$late" -gt 0 ]; then
    printf '%s  %s  (%s late controls or lost agents: timing-dependent, not comparable)\n' "$digest" "$name" "$late"
    status=1
  else
    printf '%s  %s\n' "$digest" "$name"
  fi
done
exit "${status:-0}"
