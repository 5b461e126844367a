#!/usr/bin/env bash
# Races each lockstep config and prints the SHA-256 of its replay: two builds
# that print the same digests raced identically (lockstep replays are
# byte-identical for one config and build behaviour). Used to show that a
# refactor changed no behaviour.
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
    || { echo "$name: race failed (log below)" >&2; cat "$OUT/$name.log" >&2; exit 1; }
  printf '%s  %s\n' "$(sha256sum < "$OUT/$name/race.replay" | cut -d' ' -f1)" "$name"
done
