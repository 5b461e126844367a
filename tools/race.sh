#!/usr/bin/env bash
# The main job: install what is missing, build, and run a full 2v2 race on
# the complex track (one server + four agent processes over Cyclone DDS on
# loopback). Prints the finishing order, team points and violations; writes
# out/race/{results.json,race.replay,race.svg,logs/}.
#   tools/race.sh [CONFIG] [OUT_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/tools/setup.sh"
build --target pitwall-server pitwall-agent pitwall-race pitwall-render
CONFIG="${1:-$ROOT/configs/race-2v2-complex.race}"
OUT="${2:-$ROOT/out/race}"
echo "== racing $CONFIG"
"$BUILD_DIR/bin/pitwall-race" --config "$CONFIG" --out "$OUT"
echo "== picture: $OUT/race.svg"
