#!/usr/bin/env bash
# The main job: install what is missing, build, and race the paper's
# controllers (configs/race-showcase.race: mcts-rl against fixed-lqng, 2v2 on
# the complex track, in real time) with the live web view beside it
# (pitwall-view: open the address it prints while the race runs). Prints the
# finishing order, team points and violations; writes
# out/race/{results.json,race.replay,race.svg,logs/}.
#   tools/race.sh [CONFIG] [OUT_DIR]
#   PITWALL_VIEW_PORT  port of the live view (default 8080; a busy port: any free one)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/tools/setup.sh"
build --target pitwall-server pitwall-agent pitwall-race pitwall-render pitwall-view
CONFIG="${1:-$ROOT/configs/race-showcase.race}"
OUT="${2:-$ROOT/out/race}"
BIN="$BUILD_DIR/bin"
mkdir -p "$OUT/logs"

# The live view: a read-only DDS participant (the server never waits for it)
# serving the page; it stays up 10 minutes after the race for a last look.
start_view() {
  # A view left by an earlier run of this script would show this race too.
  if [ -f "$OUT/logs/view.pid" ]; then
    OLD="$(cat "$OUT/logs/view.pid")"
    grep -q pitwall-view "/proc/$OLD/cmdline" 2> /dev/null && kill "$OLD" 2> /dev/null || true
  fi
  "$BIN/pitwall-view" --config "$CONFIG" --port "$1" --linger 600 > "$OUT/logs/view.out" 2> "$OUT/logs/view.log" &
  VIEW_PID=$!
  echo "$VIEW_PID" > "$OUT/logs/view.pid"
  for _ in $(seq 100); do
    URL="$(grep -o 'http://[^ ]*' "$OUT/logs/view.out" 2> /dev/null || true)"
    [ -n "$URL" ] && return 0
    kill -0 "$VIEW_PID" 2> /dev/null || return 1
    sleep 0.1
  done
  return 1
}
URL=""
start_view "${PITWALL_VIEW_PORT:-8080}" || start_view 0 || echo "== the live view did not start: see $OUT/logs/view.log"
[ -n "$URL" ] && echo "== live view: $URL  (open it in a browser to watch the race)"
echo "== racing $CONFIG"
"$BIN/pitwall-race" --config "$CONFIG" --out "$OUT"
echo "== picture: $OUT/race.svg"
[ -n "$URL" ] && echo "== live view (final board) stays at $URL for 10 minutes; replay: $BIN/pitwall-view --replay $OUT/race.replay"
exit 0
